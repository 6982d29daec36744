# tests/bench: no targets yet
