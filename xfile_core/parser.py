# SPDX-License-Identifier: GPL-3.0-or-later
"""Tokens to the generic tree, driven by the template registry.

Numbers are drawn from a flat stream (docs/format.md#binary-number-lists: list boundaries carry no
meaning): all consecutive NUMBERS tokens are merged into one numpy buffer, and
members take slices of it. Arrays of numeric structs are cut out of that buffer
in one step when their elements have one size, and scanned once otherwise.
Object nesting uses an explicit stack, so deep files cannot overflow Python's.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import tokens as T
from .errors import XFileError
from .templates import (
    FLOAT_TYPES,
    INT_TYPES,
    MAX_TEMPLATE_DEPTH,
    PRIMITIVES,
    STRING_TYPES,
    Member,
    Template,
    TemplateRegistry,
)
from .text_lexer import TextLexer
from .text_numbers import strict_numbers
from .tree import DataObject, Document, Reference, Rows


@dataclass(frozen=True)
class _Layout:
    """How a numeric struct flattens: ``prefix`` numbers (the count at ``count_at``), then
    ``count`` numbers, then ``suffix`` numbers. ``count_at`` is None for fixed-size structs."""

    prefix: int
    count_at: int | None
    suffix: int


class _What:
    """A member's description for error messages, formatted only when a message needs it."""

    __slots__ = ("member", "owner", "template")

    def __init__(self, template: Template, member: Member, owner) -> None:
        self.template, self.member, self.owner = template, member, owner

    def __str__(self) -> str:
        return f"{self.template.name}.{self.member.name} of {self.owner}"


class _Owner:
    """``Template name`` of an object, for messages."""

    __slots__ = ("name", "template")

    def __init__(self, template: str, name: str | None) -> None:
        self.template, self.name = template, name

    def __str__(self) -> str:
        return f"{self.template} {self.name}" if self.name else self.template


# How parse_members reads a member: the common scalar cases inline, the rest by method.
_INT, _FLOAT, _OTHER = 0, 1, 2
_UNSET = object()
# Values a count may claim beyond the bytes left: VOID members and empty strings take none.
_SLACK = 1024
_SKIPPED_NAMED = 20  # undeclared templates named in a warning each


def _flat_spec(template: Template, cache: dict) -> tuple[tuple, int] | None:
    """((name, code, sub-spec), ...) and the count of numbers, for a struct of numbers only.

    ``cache`` holds each template's answer by id: a template that uses another twice, nested
    to any depth, costs one visit per template, not one per leaf of its expansion."""
    key = id(template)
    if key in cache:
        return cache[key]
    spec = []
    width = 0
    for m in template.members:
        if m.dims:
            break
        if m.type in INT_TYPES:
            spec.append((m.name, _INT, None))
            width += 1
        elif m.type in FLOAT_TYPES:
            spec.append((m.name, _FLOAT, None))
            width += 1
        elif m.ref is not None:
            sub = _flat_spec(m.ref, cache)
            if sub is None:
                break
            spec.append((m.name, _OTHER, sub[0]))
            width += sub[1]
        else:
            break
    else:
        cache[key] = (tuple(spec), width) if width else None
        return cache[key]
    cache[key] = None
    return None


def _leaves(template: Template, cache: dict) -> int:
    """How many values a struct of ``template`` holds, leaving out its variable arrays (each is
    checked against the data when its size is read)."""
    key = id(template)
    count = cache.get(key)
    if count is None:
        count = 0
        for m in template.members:
            if any(isinstance(d, str) for d in m.dims):
                continue
            each = _leaves(m.ref, cache) if m.ref is not None else 1
            count += each * math.prod(m.dims)
        cache[key] = count
    return count


def _build(spec: tuple, numbers: list, i: int) -> tuple[dict, int]:
    """The member dict of a numbers-only struct from ``numbers[i:]``, and the index after it."""
    out = {}
    for name, code, sub in spec:
        if code == _FLOAT:
            out[name] = float(numbers[i])
            i += 1
        elif code == _INT:
            out[name] = int(numbers[i])
            i += 1
        else:
            out[name], i = _build(sub, numbers, i)
    return out, i


class Parser:
    def __init__(self, lexer, registry: TemplateRegistry, doc: Document) -> None:
        self.lex = lexer
        self.registry = registry
        self.doc = doc
        with strict_numbers():
            self.tok = lexer.next()
        self.buf: np.ndarray = np.zeros(0)
        self.bufpos = 0
        self.segments: deque[np.ndarray] = deque()
        self.queued = 0  # how many numbers the segments hold
        self.buf_offset = 0
        self._layouts: dict[int, _Layout | None] = {}
        self._leaves: dict[int, int] = {}  # id(template) -> values a struct of it holds
        self._plans: dict[int, tuple] = {}  # id(template) -> ((name, code, member), ...)
        self._flat: dict[int, tuple | None] = {}  # id(template) -> (_flat_spec, width) or None
        self._by_name: dict[str, Template | None] = {}  # template name as written -> registry entry
        self._number_run = getattr(lexer, "number_run", None)
        self.skipped: dict[str, tuple[int, int]] = {}  # undeclared template -> (first offset, count)
        self._stray: list[int] | None = None  # [first offset, count] of '}' at the top level

    # -- tokens ---------------------------------------------------------------------------
    def error(self, message: str, offset: int | None = None) -> XFileError:
        return self.lex.error(message, self.tok[2] if offset is None else offset)

    def advance(self) -> tuple:
        tok = self.tok
        self.tok = self.lex.next()
        return tok

    def skip_separators(self) -> None:
        while self.tok[0] in T.SEPARATORS:
            self.tok = self.lex.next()

    def expect(self, kind: int, context: str) -> tuple:
        if self.tok[0] != kind:
            raise self.error(f"expected {T.NAMES[kind]} {context}, found {T.describe(self.tok)}")
        return self.advance()

    # -- the number stream ----------------------------------------------------------------
    # The numbers between two non-numeric tokens are kept as a list of segments (text runs,
    # binary lists) and joined only where a single take spans segments.
    def _fill(self) -> None:
        """Queue every following NUMBERS token (separators between them allowed)."""
        self.skip_separators()
        self.buf_offset = self.tok[2]
        run = self._number_run
        if run is None and self.tok[0] == T.NUMBERS and not self.segments:
            # the common case in text: one run of numbers, then a name or a brace
            first = self.tok[1]
            self.tok = self.lex.next()
            self.skip_separators()
            if self.tok[0] != T.NUMBERS:
                self.buf, self.bufpos = first, 0
                return
            if len(first):
                self._queue(first)
        while self.tok[0] == T.NUMBERS:
            if len(self.tok[1]):
                self._queue(self.tok[1])
            if run is not None:
                for segment in run():
                    self._queue(segment)
            self.tok = self.lex.next()
            self.skip_separators()
        self._next_segment()

    def _queue(self, segment: np.ndarray) -> None:
        self.segments.append(segment)
        self.queued += len(segment)

    def _pop_segment(self) -> np.ndarray:
        segment = self.segments.popleft()
        self.queued -= len(segment)
        return segment

    def _next_segment(self) -> None:
        self.buf = self._pop_segment() if self.segments else np.zeros(0)
        self.bufpos = 0

    def numbers_left(self) -> int:
        return len(self.buf) - self.bufpos + self.queued

    def contiguous(self, n: int) -> np.ndarray:
        """At least ``n`` upcoming numbers as one array when that many follow, else all that follow."""
        if self.bufpos >= len(self.buf):
            if self.segments:
                self._next_segment()
            else:
                self._fill()
        if len(self.buf) - self.bufpos < n and self.segments:
            parts = [self.buf[self.bufpos :]]
            have = len(parts[0])
            while self.segments and have < n:
                seg = self._pop_segment()
                parts.append(seg)
                have += len(seg)
            if all(p.dtype.kind in "iu" for p in parts):
                self.buf = np.concatenate([p.astype(np.int64) for p in parts])
            else:
                self.buf = np.concatenate([p.astype(np.float64) for p in parts])
            self.bufpos = 0
        return self.buf[self.bufpos :]

    def take(self, n: int, what: str) -> np.ndarray:
        """The next ``n`` numbers; a count larger than what follows is an error, not an allocation."""
        pos = self.bufpos
        if 0 < n <= len(self.buf) - pos:
            self.bufpos = pos + n
            return self.buf[pos : pos + n]
        avail = self.contiguous(n)
        if n > len(avail):
            if len(avail) == 0:
                raise self.error(f"expected a number for {what}, found {T.describe(self.tok)}")
            raise self.error(f"expected {n} numbers for {what}, only {len(avail)} follow", self.buf_offset)
        self.bufpos += n
        return avail[:n]

    def take_string(self, what: str) -> str:
        if self.numbers_left():
            raise self.error(
                f"expected a string for {what}, found number {self.buf[self.bufpos]:g}", self.buf_offset
            )
        self.skip_separators()
        if self.tok[0] != T.STRING:
            raise self.error(f"expected a string for {what}, found {T.describe(self.tok)}")
        return self.advance()[1]

    # -- templates -------------------------------------------------------------------------
    def parse_template(self) -> Template:
        self.advance()  # 'template'
        name = self.expect(T.NAME, "after 'template'")[1]
        self.expect(T.OBRACE, f"after 'template {name}'")
        guid = self.advance()[1] if self.tok[0] == T.GUID else None
        template = Template(name=name, guid=guid)
        while self.tok[0] in (T.ARRAY, T.TYPE, T.NAME):
            template.members.append(self._template_member(template))
        if self.tok[0] == T.OBRACKET:
            template.restriction = self._restriction(name)
        self.expect(T.CBRACE, f"to close template {name}")
        template.depth = 1 + max((m.ref.depth for m in template.members if m.ref), default=0)
        if template.depth > MAX_TEMPLATE_DEPTH:
            raise self.error(
                f"template {name} nests structs {template.depth} deep (at most {MAX_TEMPLATE_DEPTH})"
            )
        return template

    def _template_member(self, template: Template) -> Member:
        is_array = self.tok[0] == T.ARRAY
        if is_array:
            self.advance()
        type_tok = self.advance()
        if type_tok[0] not in (T.TYPE, T.NAME):
            raise self.error(f"expected a member type in template {template.name}", type_tok[2])
        type_name = type_tok[1].upper() if type_tok[1].upper() in PRIMITIVES else type_tok[1]
        ref = None
        if type_name not in PRIMITIVES:
            ref = self.registry.get(type_name)
            if ref is None or ref.name.lower() == template.name.lower():
                raise self.error(
                    f"template {template.name}: member type {type_name!r} is not a declared template",
                    type_tok[2],
                )
        name = self.expect(T.NAME, f"for a member name in template {template.name}")[1]
        dims: list[int | str] = []
        while self.tok[0] == T.OBRACKET:
            self.advance()
            if self.tok[0] == T.NUMBERS and len(self.tok[1]) == 1:
                dims.append(self._count(self.advance()[1][0], f"the size of {template.name}.{name}"))
            elif self.tok[0] == T.NAME:
                ref_name = self.advance()[1]
                if not any(m.name == ref_name for m in template.members):
                    raise self.error(
                        f"template {template.name}: array {name} is sized by {ref_name!r}, "
                        f"which is not an earlier member"
                    )
                dims.append(ref_name)
            else:
                raise self.error(
                    f"expected an array size in template {template.name}, found {T.describe(self.tok)}"
                )
            self.expect(T.CBRACKET, f"after the size of {template.name}.{name}")
        if is_array and not dims:
            raise self.error(f"template {template.name}: array {name} has no size")
        self.expect(T.SEMICOLON, f"after member {template.name}.{name}")
        return Member(name=name, type=type_name, dims=tuple(dims), ref=ref)

    def _restriction(self, name: str):
        self.advance()  # '['
        if self.tok[0] == T.DOT:
            for _ in range(3):
                self.expect(T.DOT, f"in the open restriction of template {name}")
            self.expect(T.CBRACKET, f"to close the restriction of template {name}")
            return "open"
        allowed: list[tuple[str, str | None]] = []
        while self.tok[0] in (T.NAME, T.TYPE):
            child = self.advance()[1]
            guid = self.advance()[1] if self.tok[0] == T.GUID else None
            allowed.append((child, guid))
            self.skip_separators()
        self.expect(T.CBRACKET, f"to close the restriction of template {name}")
        return allowed

    # -- data ------------------------------------------------------------------------------
    def parse_members(self, template: Template, owner) -> dict[str, Any]:
        flat = self._flat.get(id(template), _UNSET)
        if flat is _UNSET:
            flat = _flat_spec(template, self._flat)
        if flat is not None:
            # Only numbers (Material, ColorRGBA, Header, AnimationOptions): one slice to Python
            # numbers, then the dicts; anything unusual (NaN counts, a run that ends early)
            # goes the member-by-member way below for its message.
            spec, width = flat
            if self.bufpos >= len(self.buf) and not self.segments:
                self._fill()  # as the first take would
            pos = self.bufpos
            if pos + width <= len(self.buf):
                try:
                    values = _build(spec, self.buf[pos : pos + width].tolist(), 0)[0]
                except (ValueError, OverflowError):
                    pass
                else:
                    self.bufpos = pos + width
                    return values
        plan = self._plans.get(id(template))
        if plan is None:
            plan = self._plans[id(template)] = tuple(
                (m.name, _INT if m.type in INT_TYPES else _FLOAT, m)
                if not m.dims and (m.type in INT_TYPES or m.type in FLOAT_TYPES)
                else (m.name, _OTHER, m)
                for m in template.members
            )
        values: dict[str, Any] = {}
        for name, code, member in plan:
            if code == _OTHER:
                what = _What(template, member, owner)
                if member.dims:
                    values[name] = self._array(member, values, what)
                else:
                    values[name] = self._single(member, what)
                continue
            buf, pos = self.buf, self.bufpos
            if pos < len(buf):
                value = buf[pos]
                self.bufpos = pos + 1
            else:
                value = self.take(1, _What(template, member, owner))[0]
            if code == _FLOAT:
                values[name] = float(value)
            else:
                try:
                    values[name] = int(value)
                except (ValueError, OverflowError):
                    raise self.error(
                        f"{_What(template, member, owner)} must be an integer, found {value}", self.buf_offset
                    ) from None
        return values

    def _single(self, member: Member, what: str):
        kind = member.type
        if kind in INT_TYPES:
            return self._integer(self.take(1, what)[0], what)
        if kind in FLOAT_TYPES:
            return float(self.take(1, what)[0])
        if kind in STRING_TYPES:
            return self.take_string(what)
        if kind == "VOID":
            return None
        return self.parse_members(member.ref, what)

    def _integer(self, value, what: str) -> int:
        if value != value or value in (np.inf, -np.inf):
            raise self.error(f"{what} must be an integer, found {value}", self.buf_offset)
        return int(value)

    def _count(self, value, what: str) -> int:
        count = self._integer(value, what)
        if count < 0:
            raise self.error(f"{what} must be a count, found {count}", self.buf_offset)
        return count

    def _dims(self, member: Member, scope: dict, what: str) -> list[int]:
        dims = []
        for dim in member.dims:
            if isinstance(dim, str):
                value = scope.get(dim)
                if not isinstance(value, int) or value < 0:
                    raise self.error(f"array size {dim} = {value!r} for {what} is not a count")
                dims.append(value)
            else:
                dims.append(dim)
        return dims

    def _array(self, member: Member, scope: dict, what: str):
        dims = self._dims(member, scope, what)
        n = math.prod(dims) if dims else 0
        kind = member.type
        if kind in INT_TYPES:
            return self.take(n, what).astype(np.int64).reshape(dims)
        if kind in FLOAT_TYPES:
            return self.take(n, what).astype(np.float64).reshape(dims)
        if kind in STRING_TYPES:
            self._check_count(n, what)
            return [self.take_string(what) for _ in range(n)]
        layout = self.layout(member.ref)
        if layout is None:
            self._check_count(n, what, max(1, _leaves(member.ref, self._leaves)))
            return [self.parse_members(member.ref, what) for _ in range(n)]
        return self._rows(member.ref, layout, n, what)

    def _check_count(self, n: int, what: str, each: int = 1) -> None:
        """Refuse ``n`` elements of ``each`` values that the bytes left cannot hold (every value
        takes a byte at least), before anything is allocated or parsed for them."""
        remaining = len(self.lex.data) - self.lex.pos + 1
        if n * each > remaining + _SLACK:
            raise self.error(
                f"count {n} for {what} is larger than the {remaining} bytes that remain"
                if each == 1
                else f"count {n} for {what} needs {n * each} values, more than the {remaining} bytes "
                "that remain"
            )

    def _rows(self, template: Template, layout: _Layout, n: int, what: str) -> Rows:
        if n == 0:
            return Rows(template.name, np.zeros(0), np.zeros(1, dtype=np.int64))
        if layout.count_at is None:
            width = layout.prefix + layout.suffix
            return Rows.of_width(template.name, self.take(n * width, what), width)
        rows = self._uniform_rows(template, layout, n)
        if rows is not None:
            return rows
        least = n * (layout.prefix + layout.suffix)
        self.contiguous(0)  # queues every number that follows
        if least > self.numbers_left():
            raise self.error(
                f"the {n} elements of {what} need {least} numbers at least, "
                f"only {self.numbers_left()} follow",
                self.buf_offset,
            )
        avail = self.contiguous(layout.prefix)
        if len(avail) < layout.prefix:
            self.take(layout.prefix, what)  # raises with the right message
        first = avail[layout.count_at]
        if not 0 <= first < 2**53 or first != int(first):
            raise self.error(
                f"{what}: element 0 has a size of {first:g}, which is not a count", self.buf_offset
            )
        width = layout.prefix + int(first) + layout.suffix
        avail = self.contiguous(n * width)
        if n * width <= len(avail):
            counts = avail[layout.count_at : n * width : width]
            if len(counts) == n and (counts == first).all():
                return Rows.of_width(template.name, self.take(n * width, what), width)
        avail = self.contiguous(self.numbers_left())
        starts = _scan_ragged(avail.tolist(), n, layout)
        if starts is None:
            raise self.error(f"the {n} elements of {what} run past the numbers that follow", self.buf_offset)
        return Rows(template.name, self.take(starts[-1], what), np.asarray(starts, dtype=np.int64))

    def _uniform_rows(self, template: Template, layout: _Layout, n: int) -> Rows | None:
        """``_rows`` when all ``n`` count-prefixed elements have one size and lie in the current
        run of numbers (animation keys, faces); None for anything else, which ``_rows`` reads
        (and reports) the long way."""
        buf, pos = self.buf, self.bufpos
        if pos + n * (layout.prefix + layout.suffix) > len(buf):
            return None
        first = buf[pos + layout.count_at]
        if not 0 <= first < 2**53 or first != int(first):
            return None
        width = layout.prefix + int(first) + layout.suffix
        end = pos + n * width
        if end > len(buf) or not (buf[pos + layout.count_at : end : width] == first).all():
            return None
        self.bufpos = end
        return Rows.of_width(template.name, buf[pos:end], width)

    def layout(self, template: Template) -> _Layout | None:
        """The flat numeric layout of a struct, or None when it holds strings or several variable arrays."""
        return _layout_of(template, self._layouts)

    # -- objects ---------------------------------------------------------------------------
    def parse_document(self) -> None:
        with strict_numbers():
            self._parse_document()

    def _parse_document(self) -> None:
        doc = self.doc
        stack: list[tuple[DataObject, Template]] = []
        while True:
            kind = self.tok[0]
            if not stack:
                if kind == T.EOF_:
                    if self._stray is not None:
                        first, count = self._stray
                        more = f" (and {count - 1} more)" if count > 1 else ""
                        doc.warnings.append(self._where(first) + f"stray '}}' at top level ignored{more}")
                    self._warn_skipped()
                    return
                if kind == T.TEMPLATE:
                    template = self.parse_template()
                    self.registry.add(template)
                    self._by_name.clear()
                    doc.templates.append(template)
                elif kind == T.NAME:
                    self._start_object(stack, doc.objects)
                elif kind == T.CBRACE:
                    if self._stray is None:
                        self._stray = [self.tok[2], 0]
                    self._stray[1] += 1
                    self.advance()
                elif kind in T.SEPARATORS:
                    self.advance()
                else:
                    raise self.error(f"expected a template or a data object, found {T.describe(self.tok)}")
                continue
            obj, template = stack[-1]
            if kind == T.CBRACE:
                self.advance()
                stack.pop()
            elif kind == T.NAME:
                self._start_object(stack, obj.children)
            elif kind == T.OBRACE:
                obj.children.append(self._reference())
            elif kind in T.SEPARATORS:
                self.advance()
            elif kind == T.EOF_:
                label = f"{obj.template} {obj.name}" if obj.name else obj.template
                raise self.error(
                    f"expected '}}' to close {label} opened at {self._where(obj.offset).rstrip(': ')}"
                )
            else:
                label = f"{obj.template} {obj.name or ''}".strip()
                raise self.error(
                    f"expected '}}', a child object or a reference in {label}, found {T.describe(self.tok)}"
                )

    def _warn_skipped(self) -> None:
        """One warning per undeclared template, the first few; the rest summed up in one."""
        skipped = list(self.skipped.items())
        for name, (first, count) in skipped[:_SKIPPED_NAMED]:
            self.doc.warnings.append(
                self._where(first)
                + f"undeclared template {name!r}: {count} object{'s' if count > 1 else ''} skipped"
            )
        rest = skipped[_SKIPPED_NAMED:]
        if rest:
            objects = sum(count for _, (_, count) in rest)
            self.doc.warnings.append(
                self._where(rest[0][1][0])
                + f"{len(rest)} more undeclared templates: {objects} objects skipped"
            )

    def _where(self, offset: int) -> str:
        return self.lex.error("", offset).args[0]

    def _start_object(self, stack: list, siblings: list) -> None:
        lex = self.lex
        start, template_name = self.tok[2], self.tok[1]
        tok = self.tok = lex.next()
        name = None
        if tok[0] in (T.NAME, T.STRING, T.TYPE):
            name = tok[1] or None  # binary writers emit empty NAME tokens for unnamed objects
            tok = self.tok = lex.next()
        elif tok[0] == T.NUMBERS and len(tok[1]) == 1 and lex.__class__ is TextLexer:
            name = lex.data[tok[2] : lex.pos].decode("latin-1").strip(" \t\r\n;,")
            tok = self.tok = lex.next()
        if tok[0] != T.OBRACE:
            self.expect(T.OBRACE, f"after {template_name}{' ' + name if name else ''}")
        tok = self.tok = lex.next()
        guid = None
        if tok[0] == T.GUID:
            guid = tok[1]
            self.tok = lex.next()
        try:
            template = self._by_name[template_name]
        except KeyError:
            template = self._by_name[template_name] = self.registry.get(template_name)
        if template is None:
            first, count = self.skipped.get(template_name, (start, 0))
            self.skipped[template_name] = (first, count + 1)
            self._skip_object()
            return
        size = self._leaves.get(id(template))
        if size is None:
            size = _leaves(template, self._leaves)
        if size > len(lex.data) - lex.pos + _SLACK:
            raise self.error(
                f"template {template_name} holds {size} values, more than the "
                f"{len(lex.data) - lex.pos} bytes that remain",
                start,
            )
        obj = DataObject(template_name, name, guid, self.parse_members(template, _Owner(template_name, name)),
                         offset=start)
        if (self.bufpos < len(self.buf) or self.segments) and self.numbers_left():
            raise self.error(
                f"{self.numbers_left()} numbers left over after the members of {template_name}"
                f"{' ' + name if name else ''}",
                self.buf_offset,
            )
        siblings.append(obj)
        stack.append((obj, template))

    def _skip_object(self) -> None:
        depth = 1
        while depth:
            kind = self.tok[0]
            if kind == T.EOF_:
                raise self.error("expected '}' to close a skipped object before the end of the data")
            if kind == T.OBRACE:
                depth += 1
            elif kind == T.CBRACE:
                depth -= 1
            self.advance()

    def _reference(self) -> Reference:
        start = self.advance()[2]  # '{'
        name = guid = None
        if self.tok[0] in (T.NAME, T.TYPE):
            name = self.advance()[1]
        if self.tok[0] == T.GUID:
            guid = self.advance()[1]
        if name is None and guid is None:
            raise self.error(f"expected a name or a GUID in a reference, found {T.describe(self.tok)}")
        self.skip_separators()
        self.expect(T.CBRACE, "to close a reference")
        return Reference(name=name, guid=guid, offset=start)


def _scan_ragged(values: list, n: int, layout: _Layout) -> list[int] | None:
    """Element starts of ``n`` count-prefixed structs in ``values``; None when they do not fit."""
    if n * (layout.prefix + layout.suffix) > len(values):
        return None  # before the table of starts is allocated from a count the file may lie about
    starts = [0] * (n + 1)
    pos, end = 0, len(values)
    prefix, count_at, suffix = layout.prefix, layout.count_at, layout.suffix
    for i in range(n):
        if pos + prefix > end:
            return None
        count = values[pos + count_at]
        if not 0 <= count < 2**53 or count != int(count):  # NaN and infinities too
            return None
        pos += prefix + int(count) + suffix
        starts[i + 1] = pos
    return starts if pos <= end else None


def _layout_of(template: Template, cache: dict) -> _Layout | None:
    """``Parser.layout``, each template's answer kept in ``cache`` by id."""
    key = id(template)
    if key not in cache:
        cache[key] = _layout_uncached(template, cache)
    return cache[key]


def _layout_uncached(template: Template, cache: dict) -> _Layout | None:
    prefix = suffix = 0
    count_at: int | None = None
    names: dict[str, int] = {}  # scalar member name -> flat position (only before the variable part)
    for member in template.members:
        if member.type in STRING_TYPES or member.type == "VOID":
            return None
        if member.ref is not None:
            sub = _layout_of(member.ref, cache)
            if sub is None or (
                member.dims and (sub.count_at is not None or any(isinstance(d, str) for d in member.dims))
            ):
                return None
            if sub.count_at is not None:
                if count_at is not None:
                    return None
                count_at = prefix + sub.count_at
                prefix += sub.prefix
                suffix = sub.suffix
                continue
            width = (sub.prefix + sub.suffix) * math.prod(member.dims or (1,))
        elif member.dims:
            variable = [d for d in member.dims if isinstance(d, str)]
            if variable:
                if count_at is not None or len(member.dims) != 1 or variable[0] not in names:
                    return None
                count_at = names[variable[0]]
                continue
            width = math.prod(member.dims)
        else:
            width = 1
            if count_at is None:
                names[member.name] = prefix
        if count_at is None:
            prefix += width
        else:
            suffix += width
    return _Layout(prefix, count_at, suffix)


def parse_template_text(text: str) -> list[Template]:
    """Parse template declarations only (the standard set)."""
    registry = TemplateRegistry()
    doc = Document()
    parser = Parser(TextLexer(text.encode(), "<standard templates>"), registry, doc)
    out = []
    while parser.tok[0] == T.TEMPLATE:
        template = parser.parse_template()
        registry.add(template)
        out.append(template)
    return out
