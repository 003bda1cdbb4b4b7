"""``python -m cosim.wheel_soil_plots``: the command of cosim.studies.wheel_soil_plots,
under the name it is documented by (the studies moved to cosim/studies/, issue 25). What
the vanes buy: ``python -m cosim.wheel_soil_plots --out DIR``.
"""
from cosim.studies.wheel_soil_plots import main

if __name__ == "__main__":
    raise SystemExit(main())
