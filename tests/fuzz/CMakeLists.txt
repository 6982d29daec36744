# tests/fuzz: no targets yet
