"""`python -m t3kr.cli`: the `t3kr` command."""

from t3kr.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
