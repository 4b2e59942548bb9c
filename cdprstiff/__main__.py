"""python -m cdprstiff"""

from .console import main

main()
