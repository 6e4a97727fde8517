# Integration tests live here; unit tests sit next to the code.
