# tests/plugin: no targets yet
