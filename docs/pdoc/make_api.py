"""Write docs/api.md, trackcore's public API, from its docstrings and type hints.

pdoc reads the API (what ``trackcore.__all__`` names, signatures with their type hints, docstrings,
which it converts from reStructuredText to Markdown) and renders the Markdown template beside this
file. Run ``python docs/pdoc/make_api.py`` after changing a docstring or the API; tests/test_api.py
fails while docs/api.md differs from what this writes.
"""

import re
from pathlib import Path

import pdoc.doc
import pdoc.render
from numpy.typing import ArrayLike

HERE = Path(__file__).resolve().parent
TARGET = HERE.parent / "api.md"
ARRAY_LIKE = pdoc.doc.formatannotation(ArrayLike)[len("Union["):-1]  # numpy's union, member by member
UNION = re.compile(r"Union\[((?:[^\[\]]|\[(?:[^\[\]]|\[[^\[\]]*\])*\])*)\]")


def render():
    """docs/api.md's text, as the code stands."""
    import trackcore

    for name in trackcore.__all__:
        getattr(trackcore, name)  # import each lazily imported name, so that pdoc finds it in the module
    pdoc.render.configure(template_directory=HERE, docformat="restructuredtext", search=False, show_source=False)
    pdoc.render.env.filters["oneline"] = oneline
    package = pdoc.doc.Module(trackcore)
    modules = {name: pdoc.doc.Module(getattr(trackcore, name)) for name in trackcore.__all__
               if name not in package.members}
    text = pdoc.render.env.get_template("api.md.jinja2").render(module=package, modules=modules)
    return re.sub(r"\n{3,}", "\n\n", text).strip() + "\n"


def oneline(signature):
    """A signature pdoc wrapped over several lines, on one, numpy's ArrayLike named as such."""
    text = re.sub(r"\(\s+", "(", re.sub(r",?\s*\n\s*(?=\))", "", re.sub(r"\n\s+", " ", str(signature).strip())))
    return array_like(text)


def array_like(text):
    """``text`` with each ``Union[...]`` holding numpy's ArrayLike written ``ArrayLike | ...``."""
    text = text.replace(ARRAY_LIKE, "ArrayLike")
    while True:
        shorter = UNION.sub(lambda m: " | ".join(_members(m.group(1))) if "ArrayLike" in m.group(1) else m.group(0),
                            text)
        if shorter == text:
            return text
        text = shorter


def _members(inside):
    members, depth, start = [], 0, 0
    for k, char in enumerate(inside + ","):
        depth += {"[": 1, "]": -1}.get(char, 0)
        if char == "," and depth == 0:
            members.append(inside[start:k].strip().replace("NoneType", "None"))
            start = k + 1
    return members


if __name__ == "__main__":
    TARGET.write_text(render(), encoding="utf-8")
    print(f"wrote {TARGET}")
