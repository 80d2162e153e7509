# SPDX-License-Identifier: GPL-3.0-or-later
"""The lossless generic tree between tokens and the typed model.

Every data object keeps its template name as written, its name, GUID, member
values and children (objects and references) in file order, so data the
typed model does not understand can still be written back.

Member values:
  - numbers and strings for scalar members (``int``, ``float``, ``str``);
  - numpy arrays for arrays of numbers (shaped by their dimensions), lists for strings;
  - ``dict`` for a struct member (its members by name);
  - :class:`Rows` for an array of numeric structs, ``list[dict]`` for other struct arrays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import XFileError
from .header import Header
from .templates import Template, TemplateRegistry


@dataclass
class Rows:
    """An array of numeric structs flattened to one number array, in file order.

    Element ``i`` is ``flat[starts[i]:starts[i + 1]]``; when every element has the same
    size, ``width`` is set and ``starts`` can be derived.
    """

    template: str
    flat: np.ndarray
    starts: np.ndarray  # n + 1 offsets into flat
    known_width: int | None = field(default=None, compare=False, repr=False)  # set when built uniform

    def __len__(self) -> int:
        return len(self.starts) - 1

    @property
    def width(self) -> int | None:
        """The common element size, or None for ragged rows."""
        if self.known_width is not None:
            return self.known_width
        if len(self) == 0:
            return 0
        sizes = np.diff(self.starts)
        return int(sizes[0]) if np.all(sizes == sizes[0]) else None

    @classmethod
    def of_width(cls, template: str, flat: np.ndarray, width: int) -> Rows:
        """Rows that all hold ``width`` numbers."""
        if not width:
            return cls(template, flat, np.zeros(1, dtype=np.int64), width)
        n = len(flat) // width
        return cls(template, flat, np.arange(0, (n + 1) * width, width, dtype=np.int64), width)

    def table(self) -> np.ndarray:
        """The rows as a 2-D array; only for rows of one width."""
        width = self.width
        if width is None:
            raise ValueError("ragged rows have no table form")
        return self.flat.reshape(len(self), width)

    @classmethod
    def uniform(cls, template: str, table: np.ndarray) -> Rows:
        table = np.asarray(table)
        width = int(np.prod(table.shape[1:])) if table.ndim > 1 else 1
        return cls.of_width(template, table.reshape(-1), width)


@dataclass
class Reference:
    """``{Name}``, ``{<GUID>}`` or ``{Name <GUID>}``: a pointer to an earlier object."""

    name: str | None = None
    guid: str | None = None
    offset: int = field(default=0, compare=False)


@dataclass
class DataObject:
    template: str
    name: str | None = None
    guid: str | None = None
    members: dict[str, Any] = field(default_factory=dict)
    children: list[DataObject | Reference] = field(default_factory=list)
    offset: int = field(default=0, compare=False)  # where the object starts, for messages

    def is_a(self, template: str) -> bool:
        """Template names match case-insensitively (real files write TextureFileName)."""
        return self.template == template or self.template.lower() == template.lower()

    def child_objects(self, template: str | None = None) -> list[DataObject]:
        return [
            c for c in self.children if isinstance(c, DataObject) and (template is None or c.is_a(template))
        ]


@dataclass
class Document:
    """A whole file as a tree: header, the file's template declarations and top-level objects."""

    header: Header = field(default_factory=Header)
    templates: list[Template] = field(default_factory=list)  # declared in the file, in order
    objects: list[DataObject] = field(default_factory=list)
    registry: TemplateRegistry | None = None  # standard templates extended by the file's
    warnings: list[str] = field(default_factory=list)
    source: str = ""
    encoding: str = ""  # what names and strings were decoded with (strings.py); "" when all ASCII
    # offset -> XFileError with the file's own position format (line:column or byte)
    error_at: Callable[[str, int], XFileError] | None = field(default=None, repr=False, compare=False)

    def error(self, message: str, offset: int = 0) -> XFileError:
        """An error located at ``offset`` of this document."""
        if self.error_at is not None:
            return self.error_at(message, offset)
        return XFileError(message, source=self.source)
