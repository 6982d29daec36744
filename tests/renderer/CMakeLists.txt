# tests/renderer: no targets yet
