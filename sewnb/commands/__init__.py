"""One module per ``python -m sewnb`` command; each defines ``register(subparsers)``."""
