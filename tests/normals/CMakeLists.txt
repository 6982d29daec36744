# tests/normals: no targets yet
