"""Explore a scenario live: sliders that re-run it as they move, in a notebook or a Voilà page.

* :mod:`.ranges`: each slider's kind and range, from the field's declaration and value;
* :mod:`.session`: the explored scenario, its comparison and the scenario file of the settings;
* :mod:`.runner`: the debounced runner (the newest request wins, one run at a time);
* :mod:`.figures`: the force and tracking plot (SVG) and the figures table;
* :mod:`.panel`: the ipywidgets panel, :func:`explore`.

Only :mod:`.panel` imports ipywidgets (``pip install -e ".[explore]"``).
"""

from .panel import Panel, Redraw, explore

__all__ = ["Panel", "Redraw", "explore"]
