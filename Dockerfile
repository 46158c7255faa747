# Cornershot agent image: `cornershot play` against an AIBirds server.
#
#   docker build -t cornershot .
#   docker run --rm --network host -e CORNERSHOT_TEAM=42 cornershot
#   docker run --rm -e CORNERSHOT_HOST=host.docker.internal -e CORNERSHOT_PORT=2004 \
#       --add-host=host.docker.internal:host-gateway -v "$PWD/records:/records" cornershot
#
# Host, port and team come from the environment; any arguments after the image name replace
# the default command, e.g. `docker run --rm cornershot cornershot demo`.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    CORNERSHOT_HOST=127.0.0.1 \
    CORNERSHOT_PORT=2004 \
    CORNERSHOT_TEAM=28888

WORKDIR /app
# the whole source tree (what the package is built from); the bundled levels ship inside the
# package as data (simulator/data/levels), so a plain, non-editable install is complete
COPY pyproject.toml README.md LICENSE MANIFEST.in ./
COPY game ./game
COPY protocol ./protocol
COPY vision ./vision
COPY planner ./planner
COPY simulator ./simulator
COPY strategy ./strategy
COPY agent ./agent
COPY cornershot ./cornershot
COPY benchmarks ./benchmarks
RUN pip install . && rm -rf /app/build && useradd --create-home --uid 1000 agent \
    && mkdir /records && chown agent /records
WORKDIR /home/agent
USER agent

# the records (shot log, screenshots, overlays) survive a restart when /records is a volume
CMD ["cornershot", "-v", "play", "--out", "/records"]
