"""``python -m hybrid_impedance ...`` is the ``hybrid-impedance`` command."""

from .present.cli import main

raise SystemExit(main())
