"""`python -m t3kr.cli`: the `t3kr` command."""

from t3kr.cli import main

raise SystemExit(main())
