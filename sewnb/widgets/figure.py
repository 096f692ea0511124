"""What every widget controller shares: a matplotlib figure shown through an ``ipywidgets.Output``."""
from __future__ import annotations


class FigureView:
    """A controller with ``fig`` and ``output``: :meth:`_redraw` shows the figure in the output
    (replacing what it showed), or does nothing before the builder sets ``output``."""

    fig = None
    output = None

    def _redraw(self):
        if self.output is None:
            return
        from IPython.display import display

        with self.output:
            self.output.clear_output(wait=True)
            display(self.fig)
