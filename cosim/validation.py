"""``python -m cosim.validation``: the command of cosim.studies.validation, under the name
it is documented by (the studies moved to cosim/studies/, issue 25). The wheel-soil
model against published single-wheel tests: ``python -m cosim.validation --out DIR
[--fit]``.
"""
from cosim.studies.validation import main

if __name__ == "__main__":
    raise SystemExit(main())
