"""The AIBirds TCP protocol: message codec, client, server and backends."""
