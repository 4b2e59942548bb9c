"""python -m cdprstiff"""

from .cli import run

run()
