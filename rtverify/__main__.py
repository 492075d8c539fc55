"""``python -m rtverify``: the same command line as the ``rtverify`` script."""

from rtverify.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
