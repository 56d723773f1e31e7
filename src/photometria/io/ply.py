"""PLY files (Turk's polygon file format): ASCII, binary little- and big-endian.

photometria reads PLY itself rather than through trimesh, whose binary reader needs every face
to have the same number of corners (a binary PLY of quads and triangles, as Blender writes, fails
there) and which keeps binary and ASCII properties in different shapes. :func:`read_ply` reads
any element and property layout: ``vertex`` gives ``x y z`` and, where all three are present,
``nx ny nz``; ``face`` gives ``vertex_indices`` (or ``vertex_index``), polygons as triangle fans.
Other elements (edges, materials, ...) and properties (colours, texture coordinates, ...) are
read past and ignored. Problems are PhotometriaError naming the file, with the line for a bad
header line; the checks of the triangles themselves (NaN, indices out of range) are
:func:`photometria.io.meshes.clean_mesh`'s.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from ..errors import PhotometriaError

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_EXPECTED = "a PLY file: ply, format, element and property lines, end_header, then the data"
_FACE_LISTS = ("vertex_indices", "vertex_index")


class _Element:
    def __init__(self, name: str, count: int, line: int):
        self.name, self.count, self.line = name, count, line
        self.props: list = []  # (name, dtype) for a scalar, (name, count dtype, item dtype) for a list

    @property
    def has_lists(self) -> bool:
        return any(len(p) == 3 for p in self.props)


def _header(path: Path, data: bytes):
    """(format, elements, offset of the data) from the header."""
    def bad(message, line=None):
        return PhotometriaError(message, _EXPECTED, file=path, line=line)

    # At the start of a line: "end_header" may also appear inside a comment.
    end = data.find(b"\nend_header") + 1 if not data.startswith(b"end_header") else 0
    end = end if end > 0 else -1
    if not data.startswith(b"ply"):
        raise bad("not a PLY file (it does not start with 'ply')", 1)
    if end < 0:
        raise bad("the header has no end_header line")
    stop = data.find(b"\n", end)
    offset = len(data) if stop < 0 else stop + 1
    try:
        text = data[:end].decode("ascii")
    except UnicodeDecodeError:
        raise bad("the header is not ASCII text") from None
    fmt, elements = None, []
    for no, raw in enumerate(text.split("\n"), start=1):
        words = raw.strip().split()
        if not words or words[0] in ("ply", "comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) < 2 or words[1] not in ("ascii", "binary_little_endian", "binary_big_endian"):
                raise bad(f"unknown PLY format {' '.join(words[1:2])!r}", no)
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise bad(f"cannot read the element line {raw.strip()!r}", no)
            elements.append(_Element(words[1], int(words[2]), no))
        elif words[0] == "property":
            if not elements:
                raise bad("a property before any element", no)
            name = words[-1] if len(words) in (3, 5) else None
            if name is not None and any(p[0] == name for p in elements[-1].props):
                raise bad(f"the {elements[-1].name} element has two properties named {name!r}", no)
            if len(words) == 5 and words[1] == "list" and words[2] in _TYPES and words[3] in _TYPES:
                if _TYPES[words[2]][0] == "f":
                    raise bad(f"a list counted by a {words[2]}", no)
                elements[-1].props.append((words[4], _TYPES[words[2]], _TYPES[words[3]]))
            elif len(words) == 3 and words[1] in _TYPES:
                elements[-1].props.append((words[2], _TYPES[words[1]]))
            else:
                raise bad(f"cannot read the property line {raw.strip()!r}", no)
        else:
            raise bad(f"unknown header line {raw.strip()!r}", no)
    if fmt is None:
        raise bad("the header has no format line")
    return fmt, elements, offset


def read_ply(path):
    """``(V (N, 3) float64, F (M, 3) int64 triangles, N (N, 3) float64 or None, short)`` of a
    PLY file. Polygons become fans (v0, vk, vk+1); ``short`` counts the faces of fewer than three
    corners, which are dropped (the caller reports them with the degenerate triangles).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise PhotometriaError(f"cannot read the mesh: {e.strerror or e}", "a readable PLY file", file=path) from None
    fmt, elements, offset = _header(path, data)
    reader = _AsciiBody(path, data[offset:]) if fmt == "ascii" else \
        _BinaryBody(path, data, offset, "<" if fmt == "binary_little_endian" else ">")
    V = N = faces = None
    for el in elements:
        columns = reader.element(el)
        if el.name == "vertex" and V is None:
            missing = [c for c in "xyz" if c not in columns]
            if missing:
                raise PhotometriaError(f"the vertex element has no {' '.join(missing)} propert{'y' if len(missing) == 1 else 'ies'}",
                                       "vertex properties x, y and z", file=path, line=el.line)
            V = np.column_stack([np.asarray(columns[c], dtype=np.float64) for c in "xyz"])
            if all(c in columns for c in ("nx", "ny", "nz")):
                N = np.column_stack([np.asarray(columns[c], dtype=np.float64) for c in ("nx", "ny", "nz")])
        elif el.name == "face" and faces is None:
            lists = {p[0] for p in el.props if len(p) == 3}
            name = next((n for n in _FACE_LISTS if n in lists), None)
            if name is None:
                raise PhotometriaError("the face element has no vertex_indices list", "property list uchar int vertex_indices",
                                       file=path, line=el.line)
            faces = columns[name]
    if V is None:
        raise PhotometriaError("the file has no vertex element", "element vertex N with x, y, z", file=path)
    if faces is None:
        raise PhotometriaError("the mesh has no valid triangle (no face element)", "element face M with vertex_indices",
                               file=path)
    counts, items = faces
    if items.dtype.kind == "f" and not (np.isfinite(items).all() and (items == np.round(items)).all()):
        # A list of floats is legal PLY; its corner numbers must still be whole.
        raise PhotometriaError("a face's vertex index is not a whole number", "integer vertex indices", file=path)
    return V, _fans(counts, items), N, int(np.count_nonzero(counts < 3))


def _fans(counts: np.ndarray, items: np.ndarray) -> np.ndarray:
    """Triangle fans of polygons given as per-face corner counts and all corners in a row."""
    counts = counts.astype(np.int64)
    items = items.astype(np.int64)
    if len(counts) and counts.min() == counts.max() and counts[0] >= 3:
        # Every face has k corners (all triangles, all quads): the fans by columns.
        k = int(counts[0])
        P = items.reshape(len(counts), k)
        return np.stack([np.repeat(P[:, :1], k - 2, axis=1), P[:, 1:-1], P[:, 2:]], axis=2).reshape(-1, 3)
    first = np.cumsum(counts) - counts
    n_tri = np.maximum(counts - 2, 0)
    face = np.repeat(np.arange(len(counts)), n_tri)
    k = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri) + 1
    c0 = first[face]
    return np.stack([items[c0], items[c0 + k], items[c0 + k + 1]], axis=1) if len(face) else np.zeros((0, 3), np.int64)


def _columns(data: bytes, dtype: np.dtype, count: int, offset: int) -> dict:
    """The fields of ``count`` packed records as contiguous arrays. A PLY record is packed (a face
    is 13 bytes: a count and three ints), so its fields are unaligned; copying each field's bytes
    out first is many times faster than converting the unaligned, strided field itself."""
    raw = np.frombuffer(data, dtype=np.uint8, count=count * dtype.itemsize, offset=offset).reshape(count, dtype.itemsize)
    out = {}
    for name in dtype.names:
        ftype, at = dtype.fields[name][:2]
        column = np.ascontiguousarray(raw[:, at:at + ftype.itemsize]).view(ftype.base)
        out[name] = column.reshape((count,) + ftype.shape)
    return out


class _BinaryBody:
    def __init__(self, path, data: bytes, offset: int, endian: str):
        self.path, self.data, self.pos, self.endian = path, data, offset, endian

    def _truncated(self, el, what=""):
        return PhotometriaError(f"the file ends inside the {el.name} element{what} (truncated?)",
                                f"{el.count} {el.name} records as the header says", file=self.path, line=el.line)

    def element(self, el: _Element) -> dict:
        e = self.endian
        if el.count == 0:
            return _empty(el)
        if not el.has_lists:
            dtype = np.dtype([(n, e + t) for n, t in el.props])
            size = dtype.itemsize * el.count
            if self.pos + size > len(self.data):
                raise self._truncated(el)
            rows = _columns(self.data, dtype, el.count, self.pos)
            self.pos += size
            return {n: rows[n] for n, _ in el.props}
        # Lists: read as if every list had the first record's length; if every count then says
        # so, that was right (the common case: all triangles). Otherwise walk record by record.
        rows = self._uniform(el)
        if rows is not None:
            return rows
        if len(el.props) == 1:
            return self._walk_one_list(el)
        return self._walk(el)

    def _walk_one_list(self, el):
        """An element that is one list (a face of any number of corners): find where each record
        starts by hopping over the counts, then gather all the items at once."""
        name, ctype, itype = el.props[0]
        data, pos, csize, isize = self.data, self.pos, np.dtype(ctype).itemsize, np.dtype(itype).itemsize
        big = "big" if self.endian == ">" else "little"
        signed = ctype[0] == "i"
        starts, counts, end = [], [], len(data)
        byte_counts = csize == 1 and not signed
        for _ in range(el.count):  # one integer read and one addition per record
            if pos + csize > end:
                raise self._truncated(el)
            n = data[pos] if byte_counts else int.from_bytes(data[pos:pos + csize], big, signed=signed)
            if n < 0:
                raise PhotometriaError(f"a {el.name} list has {n} items", "a count >= 0", file=self.path, line=el.line)
            starts.append(pos + csize)
            counts.append(n)
            pos += csize + n * isize
        if pos > end:
            raise self._truncated(el)
        self.pos = pos
        starts, counts = np.array(starts, dtype=np.int64), np.array(counts, dtype=np.int64)
        # Item j of record r lies at starts[r] + j·isize: gather their bytes, then view them.
        first = np.cumsum(counts) - counts
        item_at = np.repeat(starts - first * isize, counts) + np.arange(int(counts.sum())) * isize
        raw = np.frombuffer(data, dtype=np.uint8)
        items = raw[item_at[:, None] + np.arange(isize)].reshape(-1).view(self.endian + itype) if len(item_at) else \
            np.zeros(0, dtype=np.int64)
        return {name: (counts, items)}

    def _uniform(self, el):
        e, pos, fields, k_of = self.endian, self.pos, [], {}
        for p in el.props:
            if len(p) == 2:
                fields.append((p[0], e + p[1]))
                pos += np.dtype(p[1]).itemsize
                continue
            if pos + np.dtype(p[1]).itemsize > len(self.data):
                raise self._truncated(el)
            k = int(np.frombuffer(self.data, dtype=e + p[1], count=1, offset=pos)[0])
            if k < 0:
                return None
            k_of[p[0]] = k
            fields += [(p[0] + "#n", e + p[1]), (p[0], e + p[2], (k,))]
            pos += np.dtype(p[1]).itemsize + k * np.dtype(p[2]).itemsize
        dtype = np.dtype(fields)
        size = dtype.itemsize * el.count
        if self.pos + size > len(self.data):
            return None
        rows = _columns(self.data, dtype, el.count, self.pos)
        if any(np.any(rows[n + "#n"] != k) for n, k in k_of.items()):
            return None
        self.pos += size
        out = {}
        for p in el.props:
            if len(p) == 2:
                out[p[0]] = rows[p[0]]
            else:
                k = k_of[p[0]]
                out[p[0]] = (np.full(el.count, k, dtype=np.int64), rows[p[0]].reshape(-1))
        return out

    def _walk(self, el):
        e, data = self.endian, self.data
        scalars = {p[0]: [] for p in el.props if len(p) == 2}
        lists = {p[0]: ([], []) for p in el.props if len(p) == 3}
        codes = {t: struct.Struct(e + np.dtype(t).char) for p in el.props for t in p[1:]}
        pos = self.pos
        try:
            for _ in range(el.count):
                for p in el.props:
                    if len(p) == 2:
                        scalars[p[0]].append(codes[p[1]].unpack_from(data, pos)[0])
                        pos += codes[p[1]].size
                    else:
                        n = codes[p[1]].unpack_from(data, pos)[0]
                        pos += codes[p[1]].size
                        if n < 0:
                            raise PhotometriaError(f"a {el.name} list has {n} items", "a count >= 0",
                                                   file=self.path, line=el.line)
                        items = np.frombuffer(data, dtype=e + p[2], count=n, offset=pos) if n else np.zeros(0)
                        if len(items) < n:
                            raise struct.error("truncated")
                        lists[p[0]][0].append(n)
                        lists[p[0]][1].append(items)
                        pos += n * codes[p[2]].size
        except (struct.error, ValueError):
            raise self._truncated(el) from None
        self.pos = pos
        out = {n: np.asarray(v) for n, v in scalars.items()}
        for n, (counts, items) in lists.items():
            out[n] = (np.asarray(counts, dtype=np.int64),
                      np.concatenate(items) if items else np.zeros(0, dtype=np.int64))
        return out


class _AsciiBody:
    def __init__(self, path, body: bytes):
        self.path = path
        self.tokens = body.split()
        self.pos = 0

    def _numbers(self, el, tokens):
        try:
            return np.array(tokens, dtype=np.float64)
        except ValueError:
            bad = next(t for t in tokens if not _is_number(t))
            raise PhotometriaError(f"cannot read the {el.name} element: {bad.decode(errors='replace')[:40]!r} is not a number",
                                   "numbers, one record per line", file=self.path, line=el.line) from None

    def element(self, el: _Element) -> dict:
        t = self.tokens
        if el.count == 0:
            return _empty(el)
        if not el.has_lists:
            n = len(el.props)
            if self.pos + n * el.count > len(t):
                raise PhotometriaError(f"the file ends inside the {el.name} element (truncated?)",
                                       f"{el.count} {el.name} records as the header says", file=self.path, line=el.line)
            a = self._numbers(el, t[self.pos:self.pos + n * el.count]).reshape(el.count, n)
            self.pos += n * el.count
            return {p[0]: a[:, i] for i, p in enumerate(el.props)}
        # The common layout, one list alone with every count equal (all triangles), in one go.
        if len(el.props) == 1 and el.count and self.pos < len(t):
            k = _int_token(t[self.pos])
            if k is not None and k >= 0 and self.pos + (k + 1) * el.count <= len(t):
                a = self._numbers(el, t[self.pos:self.pos + (k + 1) * el.count]).reshape(el.count, k + 1)
                if np.all(a[:, 0] == k):
                    self.pos += (k + 1) * el.count
                    return {el.props[0][0]: (np.full(el.count, k, dtype=np.int64), _integers(self, el, a[:, 1:]))}
        scalars = {p[0]: [] for p in el.props if len(p) == 2}
        lists = {p[0]: ([], []) for p in el.props if len(p) == 3}
        pos = self.pos
        for _ in range(el.count):
            for p in el.props:
                if pos >= len(t):
                    raise PhotometriaError(f"the file ends inside the {el.name} element (truncated?)",
                                           f"{el.count} {el.name} records as the header says", file=self.path,
                                           line=el.line)
                if len(p) == 2:
                    scalars[p[0]].append(t[pos])
                    pos += 1
                    continue
                n = _int_token(t[pos])
                if n is None or n < 0 or pos + 1 + n > len(t):
                    raise PhotometriaError(f"cannot read a {el.name} list: {t[pos].decode(errors='replace')[:40]!r} "
                                           "is not its length, or the file ends inside it",
                                           "a count, then that many numbers", file=self.path, line=el.line)
                lists[p[0]][0].append(n)
                lists[p[0]][1].extend(t[pos + 1:pos + 1 + n])
                pos += 1 + n
        self.pos = pos
        out = {n: self._numbers(el, v) for n, v in scalars.items()}
        for n, (counts, items) in lists.items():
            out[n] = (np.asarray(counts, dtype=np.int64), _integers(self, el, self._numbers(el, items)))
        return out


def _empty(el: _Element) -> dict:
    """The columns of an element with no records."""
    return {p[0]: (np.zeros(0) if len(p) == 2 else (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)))
            for p in el.props}


def _integers(body, el, a: np.ndarray) -> np.ndarray:
    if a.size and (not np.all(np.isfinite(a)) or np.any(a != np.round(a)) or np.abs(a).max() > 2 ** 62):
        raise PhotometriaError(f"the {el.name} element has an index that is not an integer", "integer vertex indices",
                               file=body.path, line=el.line)
    return a.astype(np.int64).reshape(-1)


def _int_token(tok: bytes):
    try:
        return int(tok)
    except ValueError:
        return None


def _is_number(tok: bytes) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False
