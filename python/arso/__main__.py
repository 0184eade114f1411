"""``python -m arso``: the ``arso`` command (see :func:`arso.cli.main`)."""

from arso.cli import main

__all__: list[str] = []

if __name__ == "__main__":
    raise SystemExit(main())
