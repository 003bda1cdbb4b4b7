"""``python -m cosim.rigid_reference``: the command of cosim.studies.rigid_reference, under
the name it is documented by (the studies moved to cosim/studies/, issue 25). Reference
calculation of the paper's regime: rigid vanes on rigid faceted ground with Adams'
IMPACT contact, ``python -m cosim.rigid_reference --out DIR``.
"""
from cosim.studies.rigid_reference import main

if __name__ == "__main__":
    raise SystemExit(main())
