"""python -m samara_nlp: the samara command."""
from .cli import main

raise SystemExit(main())
