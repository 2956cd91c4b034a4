"""The ``slamlens`` command: one module per subcommand, each with ``register(subparsers)``."""
