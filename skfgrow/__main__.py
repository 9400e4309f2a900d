"""``python -m skfgrow``: same as the ``skfgrow`` command."""
from .cli import main

raise SystemExit(main())
