"""cdprstiff: stiffness and workspace sweeps of planar cable-driven parallel robots with
pulley differentials (Birglen & Gouttefarde, CableCon 2019)."""

__version__ = "0.1.0"
