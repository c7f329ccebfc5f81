"""Application code on top of the command line: the demo, its example recordings and the
reference tables of README.md."""
