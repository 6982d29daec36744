# tests/core: no targets yet
