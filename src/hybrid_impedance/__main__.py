"""``python -m hybrid_impedance ...`` is the ``hybrid-impedance`` command."""

from .present.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
