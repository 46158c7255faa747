"""Which shot to take: candidates, the choice between them, fallbacks and the scene memory."""
