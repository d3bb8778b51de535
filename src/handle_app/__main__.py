"""``python -m handle_app`` is ``handle-app``."""

from handle_app.cli.main import main

raise SystemExit(main())
