"""``python -m kernel``: the fabkernel command line."""

from __future__ import annotations

from kernel.cli.command import main

raise SystemExit(main())
