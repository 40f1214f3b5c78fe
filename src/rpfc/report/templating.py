"""The Jinja2 environment of the HTML pages: every value the templates show is escaped
by the engine (autoescape on).

The templates (``rpfc/report/templates/*.html.j2``) hold the markup; Python passes them
plain data. :func:`render` returns :class:`markupsafe.Markup` — markup this package
generated from escaped parts — so a fragment rendered by one template can be placed in
another without being escaped twice. A plain ``str`` given to a template is always
escaped, so text from a scenario, a campaign folder or a file name cannot become markup.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from markupsafe import Markup

__all__ = ["environment", "macros", "render"]


@lru_cache(maxsize=1)
def environment() -> Any:
    """The Jinja2 environment of the report templates (autoescape on, undefined names
    raise)."""
    import jinja2

    return jinja2.Environment(
        loader=jinja2.PackageLoader("rpfc.report", "templates"),
        autoescape=True,  # every {{ value }} escaped, in every template
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )


def render(template: str, /, **context: Any) -> Markup:
    """Render ``templates/TEMPLATE`` with ``context``; the result is markup.

    Examples
    --------
    >>> page = render("table.html.j2", cls="", head=["<a>"], rows=[[{"text": "1 & 2"}]])
    >>> "<th>&lt;a&gt;</th>" in page, "<td>1 &amp; 2</td>" in page
    (True, True)
    """
    # Markup: the engine escaped every value of the context while rendering
    return Markup(environment().get_template(template).render(**context))


def macros(template: str) -> Any:
    """The macros of ``templates/TEMPLATE``, callable from Python; each returns markup
    (autoescape on: the engine escapes their arguments).

    Examples
    --------
    >>> str(macros("sections.html.j2").notes(["a < b"]))
    '<p>a &lt; b</p>'
    """
    return environment().get_template(template).module
