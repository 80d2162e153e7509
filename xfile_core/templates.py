# SPDX-License-Identifier: GPL-3.0-or-later
"""Template declarations: the standard set and a registry the file's own declarations extend."""

from __future__ import annotations

from dataclasses import dataclass, field

# Primitive type keywords (docs/format.md#text-tokens), upper-cased. BYTE, ULONGLONG are in the
# docs' reserved list.
INT_TYPES = frozenset({"WORD", "DWORD", "CHAR", "UCHAR", "SWORD", "SDWORD", "BYTE", "ULONGLONG"})
FLOAT_TYPES = frozenset({"FLOAT", "DOUBLE"})
STRING_TYPES = frozenset({"STRING", "CSTRING", "UNICODE", "LPSTR"})
PRIMITIVES = INT_TYPES | FLOAT_TYPES | STRING_TYPES | {"VOID"}

MAX_TEMPLATE_DEPTH = 32  # nesting of struct members; deeper declarations are refused


@dataclass(frozen=True)
class Member:
    """``type name;`` or ``array type name[dim]...;`` (a dim is an int or an earlier member's name)."""

    name: str
    type: str  # upper-case primitive keyword, or a template name as written
    dims: tuple[int | str, ...] = ()
    # The struct template, bound when declared so that a later redeclaration cannot form a cycle.
    ref: Template | None = field(default=None, compare=False, repr=False)

    @property
    def is_array(self) -> bool:
        return bool(self.dims)


@dataclass
class Template:
    name: str
    guid: str | None = None  # upper-case, without braces
    members: list[Member] = field(default_factory=list)
    restriction: str | list[tuple[str, str | None]] | None = None  # None closed, "open", or names
    depth: int = 1  # 1 + deepest struct member


def _shape(t: Template) -> tuple:
    # BYTE and UCHAR are one type (the binary encoding writes BYTE as UCHAR); LPSTR is STRING.
    types = {"BYTE": "UCHAR", "LPSTR": "STRING"}
    members = tuple((m.name.lower(), types.get(m.type.upper(), m.type.upper()),
                     tuple(str(d).lower() for d in m.dims)) for m in t.members)
    restriction = t.restriction
    if isinstance(restriction, list):  # the children a template admits: a set, in any order
        restriction = tuple(sorted((n.lower(), (g or "").upper()) for n, g in restriction))
    return (t.guid or "").upper(), members, restriction


def same_declaration(a: Template, b: Template) -> bool:
    """Whether two declarations of one name declare the same data (GUID, members, children)."""
    return _shape(a) == _shape(b)


class TemplateRegistry:
    """Templates by case-insensitive name; later registrations override earlier ones."""

    def __init__(self, templates: list[Template] | None = None) -> None:
        self._by_name: dict[str, Template] = {}
        for template in templates or []:
            self.add(template)

    def add(self, template: Template) -> None:
        self._by_name[template.name.lower()] = template

    def get(self, name: str) -> Template | None:
        return self._by_name.get(name.lower())

    def __contains__(self, name: str) -> bool:
        return name.lower() in self._by_name

    def names(self) -> list[str]:
        """Every registered template name, as declared."""
        return [t.name for t in self._by_name.values()]

    def copy(self) -> TemplateRegistry:
        other = TemplateRegistry()
        other._by_name = dict(self._by_name)
        return other

    def dependencies(self, template: Template) -> list[Template]:
        """``template`` after every template its members use, each once, in declaration order."""
        out: list[Template] = []
        seen: set[str] = set()

        def visit(t: Template) -> None:
            key = t.name.lower()
            if key in seen:
                return
            seen.add(key)
            for m in t.members:
                if m.ref is not None:
                    visit(m.ref)
            out.append(t)

        visit(template)
        return out
