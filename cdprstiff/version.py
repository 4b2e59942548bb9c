"""The version of cdprstiff, alone in a module: the package's top (``cdprstiff.__version__``), the
build (``pyproject.toml``) and the files a sweep writes (``cdprstiff_version``) read it here, so
that nothing below the top imports the package itself."""

__version__ = "0.1.0"
