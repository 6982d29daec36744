# tests/reconstruct: no targets yet
