"""The jinja2 environment: templates from ``generators/<target>/``, filters in one place."""

from __future__ import annotations

from functools import cache
from typing import Any

import jinja2

from highlap_mde._resources import data_dir

__all__ = ["environment", "render", "FILTERS"]


def _fmt(value: float, digits: int = 5) -> str:
    """A float with a fixed number of decimals (Fig. 6 prints ``1.20000``)."""
    return f"{float(value):.{digits}f}"


def _vec(values: Any, digits: int = 4) -> str:
    return "(" + ", ".join(f"{float(v):.{digits}f}" for v in values) + ")"


def _filters() -> dict[str, Any]:
    from highlap_mde.codegen.pyexpr import comment, pycondition, pyfloat, pyframe, pystr, slug

    return {"fmt": _fmt, "vec": _vec, "pyfloat": pyfloat, "pyframe": pyframe, "pystr": pystr,
            "pycondition": pycondition, "slug": slug, "comment": comment}


#: every filter the templates may use, registered in this one place
FILTERS = _filters()


@cache
def environment(target: str) -> jinja2.Environment:
    """The environment of one target folder (``generators/<target>``)."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(data_dir("generators") / target)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )
    env.filters.update(FILTERS)
    return env


def render(target: str, template: str, **context: Any) -> str:
    """Render ``generators/<target>/<template>`` with ``context``."""
    return environment(target).get_template(template).render(**context)
