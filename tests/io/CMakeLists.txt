# tests/io: no targets yet
