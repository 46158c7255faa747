"""The offline game: Science Birds levels, pymunk physics, screenshots, a protocol backend."""
