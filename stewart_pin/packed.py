"""A bundle's arrays packed into one float64, one int64 and one bool buffer, for the compiled loop.

numba unboxes every array argument of a compiled call (about 0.1-0.2 us each, through the
compiled entry point), and the compiled loop's named bundles hold about a hundred arrays: that
unboxing cost more than the arithmetic of a mechanism interval. :func:`pack` copies a bundle
(a NamedTuple whose fields are annotated with the kinds below, or ``float``, ``int``,
``bool``) into a :class:`Packed`, four arrays, and gives the same NamedTuple of views into
them for Python; inside a kernel :func:`unpack` rebuilds the NamedTuple of views from the
packed arrays (fixed offsets and shapes in :attr:`Packed.layout`), so the kernels keep reading
named fields (``st.theta_hat``), never positions. The views are C-ordered arrays of the same
numba types the kernels get elsewhere (float64, int64, bool), so no kernel compiles a second
copy. :func:`copy_back` writes what a kernel changed back into the arrays a bundle was packed from
(their owners' own: the controller's ``theta_hat``, the supervisor's, the simulator's state).
"""

from __future__ import annotations

import typing
from typing import Annotated, Any, NamedTuple

import numpy as np
from numba import carray
from numba.core import types
from numba.extending import intrinsic, overload

__all__ = [
    "ArrayKind",
    "BoolArray1",
    "FloatArray1",
    "FloatArray2",
    "FloatArray3",
    "FloatArray4",
    "IntArray1",
    "IntArray2",
    "Packed",
    "copy_back",
    "field_kinds",
    "pack",
    "unpack",
]


class ArrayKind(NamedTuple):
    """What an array field of a packed bundle holds: ``"float"``, ``"int"`` or ``"bool"``
    items, in ``ndim`` dimensions."""

    items: str
    ndim: int


FloatArray1 = Annotated[np.ndarray, ArrayKind("float", 1)]
FloatArray2 = Annotated[np.ndarray, ArrayKind("float", 2)]
FloatArray3 = Annotated[np.ndarray, ArrayKind("float", 3)]
FloatArray4 = Annotated[np.ndarray, ArrayKind("float", 4)]
IntArray1 = Annotated[np.ndarray, ArrayKind("int", 1)]
IntArray2 = Annotated[np.ndarray, ArrayKind("int", 2)]
BoolArray1 = Annotated[np.ndarray, ArrayKind("bool", 1)]

# the columns of Packed.layout
_OFFSET, _SHAPE, _LAYOUT_WIDTH = 0, 1, 5
_MAX_NDIM = _LAYOUT_WIDTH - _SHAPE


class Packed(NamedTuple):
    """A bundle's values in four arrays (see :func:`pack`)."""

    floats: np.ndarray  # float64: the float arrays' entries (C order) and the float scalars
    ints: np.ndarray  # int64: the int arrays' entries and the int scalars
    bools: np.ndarray  # bool: the bool arrays' entries and the bool scalars
    layout: np.ndarray  # int64 (fields, 5): per field its offset, then its shape (0-padded)


_KINDS: dict[type, tuple[tuple[str, Any], ...]] = {}


def field_kinds(cls: type) -> tuple[tuple[str, Any], ...]:
    """``(name, kind)`` of every field of the bundle class ``cls``: an :class:`ArrayKind`, or
    ``float``, ``int``, ``bool`` for a scalar. Raises TypeError for any other annotation."""
    kinds = _KINDS.get(cls)
    if kinds is None:
        hints = typing.get_type_hints(cls, include_extras=True)
        found = []
        for name in cls._fields:
            hint = hints[name]
            if hint in (float, int, bool):
                found.append((name, hint))
                continue
            meta = [m for m in getattr(hint, "__metadata__", ()) if isinstance(m, ArrayKind)]
            if len(meta) != 1:
                raise TypeError(
                    f"{cls.__name__}.{name}: a packed bundle's field is float, int, bool or an "
                    f"array kind of stewart_pin.packed (FloatArray1 ...), not {hint!r}"
                )
            found.append((name, meta[0]))
        kinds = _KINDS[cls] = tuple(found)
    return kinds


def _items(kind: Any) -> str:
    """Which buffer of :class:`Packed` holds a field of this kind."""
    if isinstance(kind, ArrayKind):
        return kind.items
    return {float: "float", int: "int", bool: "bool"}[kind]


_BUFFER = {"float": 0, "int": 1, "bool": 2}  # the buffers' places in Packed
_DTYPE = {"float": np.float64, "int": np.int64, "bool": np.bool_}


def pack(bundle: Any) -> tuple[Packed, Any]:
    """``(packed, views)``: the bundle's values copied into a :class:`Packed`, and a bundle of
    the same class whose arrays are views into it (scalars as they were). Raises TypeError
    when a value does not match its field's kind."""
    cls = type(bundle)
    kinds = field_kinds(cls)
    sizes = []
    counts = dict.fromkeys(_BUFFER, 0)
    for (name, kind), value in zip(kinds, bundle, strict=True):
        if isinstance(kind, ArrayKind):
            array = np.asarray(value)
            if array.ndim != kind.ndim or array.dtype.kind not in {
                "float": "f", "int": "iu", "bool": "b"
            }[kind.items]:  # fmt: skip
                raise TypeError(
                    f"{cls.__name__}.{name}: expected a {kind.ndim}-D {kind.items} array, got "
                    f"{array.ndim}-D {array.dtype}"
                )
            size = array.size
        else:
            size = 1
        sizes.append(size)
        counts[_items(kind)] += size
    buffers = {items: np.empty(n, dtype=_DTYPE[items]) for items, n in counts.items()}
    layout = np.zeros((len(kinds), _LAYOUT_WIDTH), dtype=np.int64)
    views = []
    at = dict.fromkeys(_BUFFER, 0)
    for k, ((_, kind), value, size) in enumerate(zip(kinds, bundle, sizes, strict=True)):
        items = _items(kind)
        target, offset = buffers[items], at[items]
        layout[k, _OFFSET] = offset
        if isinstance(kind, ArrayKind):
            array = np.asarray(value)
            layout[k, _SHAPE:_SHAPE + array.ndim] = array.shape
            view = target[offset:offset + size].reshape(array.shape)
            view[...] = array
            views.append(view)
        else:
            target[offset] = value
            views.append(value)
        at[items] += size
    packed = Packed(buffers["float"], buffers["int"], buffers["bool"], layout)
    return packed, cls(*views)


def unpack(cls: type, packed: Packed) -> Any:
    """The bundle of class ``cls`` whose arrays are views into ``packed`` (as :func:`pack`
    gave); in a kernel, the same from the compiled arrays (no copy)."""
    values = []
    for k, (_, kind) in enumerate(field_kinds(cls)):
        offset = int(packed.layout[k, _OFFSET])
        if isinstance(kind, ArrayKind):
            shape = tuple(int(d) for d in packed.layout[k, _SHAPE:_SHAPE + kind.ndim])
            target = packed[_BUFFER[kind.items]]
            values.append(target[offset:offset + int(np.prod(shape))].reshape(shape))
        else:
            values.append(kind(packed[_BUFFER[_items(kind)]][offset]))
    return cls(*values)


@intrinsic
def _address(typingctx, buffer, offset):
    """A pointer to entry ``offset`` of a 1-D buffer (for :func:`numba.carray`)."""
    signature = types.CPointer(buffer.dtype)(buffer, types.intp)

    def codegen(context, builder, sig, args):
        array = context.make_array(sig.args[0])(context, builder, args[0])
        return builder.gep(array.data, [args[1]])

    return signature, codegen


def _field_source(k: int, kind: Any) -> tuple[str, str]:
    """The compiled :func:`unpack`'s bounds check (or ``""``) and expression of field ``k``.

    An array field's view is a C-ordered array on the buffer's memory made with
    :func:`numba.carray`: it holds no reference of its own (a sliced view costs two atomic
    reference counts, and a reshaped one a helper call: together more than unboxing the array
    was), which is sound while the packed arrays outlive the call, as a kernel's arguments do.
    """
    offset = f"at[{k}, {_OFFSET}]"
    source = {"float": "f", "int": "i", "bool": "b"}[_items(kind)]
    if not isinstance(kind, ArrayKind):
        return "", f"{source}[{offset}]"
    dims = [f"at[{k}, {_SHAPE + d}]" for d in range(kind.ndim)]
    size = " * ".join(dims)
    check = (
        f"    if {offset} < 0 or {offset} + {size} > {source}.shape[0]:\n"
        f"        raise IndexError(\"a packed bundle's layout reaches beyond its buffer\")\n"
    )
    return check, f"carray(_address({source}, {offset}), ({', '.join(dims)},))"


@overload(unpack)
def _unpack_compiled(cls, packed):
    """The compiled :func:`unpack`: its code written for the class's fields."""
    if not isinstance(cls, types.NamedTupleClass):
        return None
    target = cls.instance_class
    parts = [_field_source(k, kind) for k, (_, kind) in enumerate(field_kinds(target))]
    values = ",\n        ".join(value for _, value in parts)
    source = (
        "def unpack_impl(cls, packed):\n"
        "    f, i, b, at = packed.floats, packed.ints, packed.bools, packed.layout\n"
        + "".join(check for check, _ in parts)
        + f"    return target(\n        {values},\n    )\n"
    )
    scope: dict[str, Any] = {"target": target, "carray": carray, "_address": _address}
    exec(compile(source, f"<unpack {target.__name__}>", "exec"), scope)
    return scope["unpack_impl"]


def copy_back(views: Any, originals: Any, skip: tuple[str, ...] = ()) -> None:
    """Every array of the bundle ``views`` (from :func:`pack`) written back into the same
    field of ``originals`` (the bundle it was packed from), but the fields named in ``skip``."""
    for name, view, original in zip(type(views)._fields, views, originals, strict=True):
        if name in skip or not isinstance(view, np.ndarray):
            continue
        original[...] = view
