"""A geometry recording: parse it (CSV text or JSON arrays) and check it is plausible.

Columns (units in the names, as everywhere in trackvib): ``chainage_m`` (m along the line),
``longitudinal_level_mm`` and optionally ``longitudinal_level_right_mm`` (mm). Every problem is
a ``RecordingError`` naming the column (and the row where there is one), so the service can
answer a 422 whose ``loc`` is the column.

The plausibility limits below are trackvib choices (assumed): EN 13848 fixes no file format.

**Sign convention.** A recording is stored with a low spot (a dip) negative, as recording-car
plots and EN 13848 show the longitudinal level (``STORED_SIGN`` = ``"down_negative"``). An
upload says its own convention (``sign``, one of ``SIGNS``); ``parse_csv`` and
``profile_from_arrays`` convert it once, so every ``Profile`` is in the stored convention. The
solver takes positive = down: ``solver_level_mm`` is the one conversion a study makes.

**CSV.** The delimiter (comma, semicolon or tab) is read from the header line; with a semicolon
or tab a decimal comma is accepted (``12000,25;-1,5``). A gzip-compressed file is unpacked by
``gunzip`` (at most ``MAX_CSV_BYTES`` once unpacked).
"""

from __future__ import annotations

import csv
import io
import math
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import BinaryIO

import numpy as np

from trackvib.geometry.en13848 import D1_MAX_WAVELENGTH_M, D1_MIN_WAVELENGTH_M

CHAINAGE = "chainage_m"
LEVEL = "longitudinal_level_mm"
LEVEL_RIGHT = "longitudinal_level_right_mm"
COLUMNS = (CHAINAGE, LEVEL, LEVEL_RIGHT)
REQUIRED = (CHAINAGE, LEVEL)

MAX_GAP_M = 5.0  # assumed: a longer step between samples is a gap (a lost stretch of data)
MAX_SAMPLE_INTERVAL_M = 1.0  # assumed: the D1 band (3 m) needs a fine sampling (Nyquist 1.5 m)
MIN_SAMPLE_INTERVAL_M = 0.01  # assumed: finer than 1 cm looks like chainage in km
MIN_LENGTH_M = 2 * D1_MAX_WAVELENGTH_M  # assumed: two of the longest D1 wavelengths
MAX_LEVEL_MM = 200.0  # assumed: |level| beyond 200 mm looks like micrometres or heights
MIN_LEVEL_RANGE_MM = 0.1  # assumed: a (non-zero) range under 0.1 mm looks like metres
SPIKE_MM = 15.0  # assumed: a sample this far from the mean of its two neighbours is a spike
MAX_SAMPLES = 2_000_000  # 500 km at 0.25 m
# assumed: MAX_SAMPLES rows of three columns at up to 50 characters a row
MAX_CSV_BYTES = 100_000_000
CHUNK_ROWS = 50_000  # rows turned into numbers at a time (assumed: a few ms of work each)
READ_BYTES = 1 << 16  # bytes read (or unpacked) from the stream at a time (assumed)
GZIP_MAGIC = b"\x1f\x8b"

# how an upload's level values are signed: value -> what it means
SIGNS: dict[str, str] = {
    "down_negative": "a low spot (dip) is negative, as recording-car plots and EN 13848 show "
    "the longitudinal level",
    "down_positive": "a low spot (dip) is positive (a downward displacement, as trackvib's "
    "solver takes it)",
}
SIGN_LABELS: dict[str, str] = {  # short, for the upload form's select
    "down_negative": "dip negative",
    "down_positive": "dip positive",
}
DEFAULT_SIGN = "down_negative"
STORED_SIGN = "down_negative"  # the convention of every stored Profile
# the factor from an upload's convention to the stored one
_TO_STORED = {"down_negative": 1.0, "down_positive": -1.0}
DELIMITERS = (",", ";", "\t")
DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab"}
DELIMITER_HELP = "separate the columns with a comma, a semicolon or a tab"


class RecordingError(ValueError):
    """A bad recording: ``column`` is the column at fault, ``row`` the 0-based sample (or
    None)."""

    def __init__(self, column: str | None, msg: str, row: int | None = None):
        super().__init__(msg)
        self.column = column
        self.msg = msg
        self.row = row


class RecordingFileError(RecordingError):
    """A file that cannot be read as text at all: not UTF-8, or a broken gzip file."""


class RecordingTooLargeError(RecordingError):
    """A compressed recording that unpacks beyond ``MAX_CSV_BYTES``."""


def check_sign(sign: str) -> float:
    """The factor from ``sign``'s convention to the stored one; RecordingError naming
    ``sign`` for an unknown value."""
    try:
        return _TO_STORED[sign]
    except (KeyError, TypeError):
        raise RecordingError(
            "sign", f"unknown sign {sign!r}: one of {', '.join(map(repr, SIGNS))}"
        ) from None


def solver_level_mm(level_mm: np.ndarray) -> np.ndarray:
    """A stored level (mm, ``STORED_SIGN``: a dip negative) in the solver's convention
    (mm, positive = down)."""
    return -np.asarray(level_mm, dtype=float)


def gunzip(data: bytes, max_bytes: int = MAX_CSV_BYTES) -> bytes:
    """The content of gzip ``data`` (one or more members); RecordingError if it is not gzip,
    RecordingTooLargeError if it unpacks beyond ``max_bytes``."""
    out = bytearray()
    rest = data
    while rest:
        d = zlib.decompressobj(wbits=16 + zlib.MAX_WBITS)
        try:
            out += d.decompress(rest, max_bytes + 1 - len(out))
        except zlib.error as err:
            raise RecordingFileError(None, f"not a readable gzip file: {err}") from None
        if len(out) > max_bytes or d.unconsumed_tail:
            raise RecordingTooLargeError(
                None,
                f"the gzip file decompresses to more than {max_bytes / 1e6:g} MB, the most a "
                "recording may hold: split the recording",
            )
        if not d.eof:
            raise RecordingFileError(None, "the gzip file is truncated")
        rest = d.unused_data
    return bytes(out)


def _delimiter(line: str) -> str:
    """The delimiter of the header line: the one of DELIMITERS it holds."""
    found = [d for d in DELIMITERS if d in line]
    if not found:
        raise RecordingError(
            None,
            f"no delimiter found in the header line {line.strip()[:80]!r}: {DELIMITER_HELP}",
        )
    if len(found) > 1:
        names = " and ".join(DELIMITER_NAMES[d] for d in found)
        raise RecordingError(
            None,
            f"the header line mixes delimiters ({names}): {DELIMITER_HELP}, one for the whole file",
        )
    return found[0]


@dataclass(frozen=True)
class Profile:
    """A validated recording: chainage (m) and level(s) (mm), numpy arrays of one length."""

    chainage_m: np.ndarray
    longitudinal_level_mm: np.ndarray
    longitudinal_level_right_mm: np.ndarray | None = None

    @property
    def samples(self) -> int:
        return int(self.chainage_m.size)

    @property
    def sample_interval_m(self) -> float:
        return float(np.median(np.diff(self.chainage_m)))

    @property
    def columns(self) -> list[str]:
        return [c for c in COLUMNS if getattr(self, c) is not None]


def parse_csv(text: str, max_gap_m: float = MAX_GAP_M, sign: str = DEFAULT_SIGN) -> Profile:
    """A recording from CSV text (``read_csv`` of its UTF-8 bytes)."""
    return read_csv(io.BytesIO(text.encode("utf-8")), max_gap_m=max_gap_m, sign=sign)


class _Chunks(io.RawIOBase):
    """A read-only binary stream over an iterator of byte chunks."""

    def __init__(self, chunks: Iterator[bytes]) -> None:
        self._chunks = chunks
        self._rest = b""

    def readable(self) -> bool:
        return True

    def readinto(self, b) -> int:
        while not self._rest:
            self._rest = next(self._chunks, b"")
            if not self._rest:
                return 0
        n = min(len(b), len(self._rest))
        b[:n] = self._rest[:n]
        self._rest = self._rest[n:]
        return n


def _unpacked_chunks(stream: BinaryIO, max_bytes: int) -> Iterator[bytes]:
    """The content of ``stream`` in chunks of at most READ_BYTES: as it is, or gunzipped
    (one or more members, found by the gzip magic) and then at most ``max_bytes``."""
    pending = stream.read(READ_BYTES)
    if pending[:2] != GZIP_MAGIC:
        while pending:
            yield pending
            pending = stream.read(READ_BYTES)
        return
    d = zlib.decompressobj(wbits=16 + zlib.MAX_WBITS)
    total = 0
    while True:
        if d.eof:  # a member ended: another may follow
            pending = d.unused_data or stream.read(READ_BYTES)
            if not pending:
                return
            d = zlib.decompressobj(wbits=16 + zlib.MAX_WBITS)
        elif not pending:
            pending = stream.read(READ_BYTES)
            if not pending:
                raise RecordingFileError(None, "the gzip file is truncated")
        try:
            out = d.decompress(pending, READ_BYTES)
        except zlib.error as err:
            raise RecordingFileError(None, f"not a readable gzip file: {err}") from None
        pending = d.unconsumed_tail
        total += len(out)
        if total > max_bytes:
            raise RecordingTooLargeError(
                None,
                f"the gzip file decompresses to more than {max_bytes / 1e6:g} MB, the most a "
                "recording may hold: split the recording",
            )
        if out:
            yield out


def _text_lines(stream: BinaryIO, max_bytes: int) -> Iterator[str]:
    """The lines of ``stream`` (plain or gzip) as UTF-8 text, a BOM dropped; a
    RecordingFileError when it is not UTF-8."""
    raw = io.BufferedReader(_Chunks(_unpacked_chunks(stream, max_bytes)), READ_BYTES)
    text = io.TextIOWrapper(raw, encoding="utf-8-sig", newline="")
    try:
        yield from text
    except UnicodeDecodeError:
        raise RecordingFileError(None, "the file is not UTF-8 text") from None


def _header(
    lines: Iterator[str], columns: Sequence[str] = COLUMNS, required: Sequence[str] = REQUIRED
) -> tuple[str, list[str], int]:
    """(delimiter, column names, file lines before the header) of the CSV's header line, the
    first line that is not blank; ``columns`` the names it may hold, ``required`` those it
    must."""
    skipped = 0
    for line in lines:
        if line.strip():
            break
        skipped += 1
    else:
        raise RecordingError(required[0], "the file is empty (expected a header line)")
    delim = _delimiter(line)
    header = [h.strip() for h in next(csv.reader([line], delimiter=delim))]
    unknown = [h for h in header if h not in columns]
    if unknown:
        raise RecordingError(
            unknown[0], f"unknown column {unknown[0]!r} (columns: {', '.join(columns)})"
        )
    for col in required:
        if col not in header:
            raise RecordingError(col, f"column {col!r} missing from the header line")
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise RecordingError(dup, f"column {dup!r} appears twice in the header line")
    return delim, header, skipped + 1


def _numbers(
    header: list[str], rows: list[list[str]], line_of: list[int], first: int, comma: bool
) -> list[np.ndarray]:
    """The columns of one chunk of rows as float arrays; ``first``: the chunk's first sample."""
    out = []
    for h, cells in zip(header, zip(*rows, strict=True), strict=True):
        try:
            values = [float(c.replace(",", ".")) for c in cells] if comma else [*map(float, cells)]
        except ValueError:
            i = next(i for i, c in enumerate(cells) if not _is_number(c, comma))
            raise RecordingError(
                h, f"line {line_of[i]}: {cells[i].strip()!r} is not a number", first + i
            ) from None
        out.append(np.array(values, dtype=float))
    return out


def read_csv(
    stream: BinaryIO,
    max_gap_m: float = MAX_GAP_M,
    sign: str = DEFAULT_SIGN,
    *,
    max_samples: int | None = None,
    max_bytes: int = MAX_CSV_BYTES,
    chunk_rows: int = CHUNK_ROWS,
    progress: Callable[[int], None] | None = None,
) -> Profile:
    """A recording from a binary stream of CSV (UTF-8; gzip-compressed is unpacked, at most
    ``max_bytes`` then), read as it comes: a header line naming the columns (any order; other
    columns are refused so a misspelt one is not silently dropped), the delimiter (comma,
    semicolon or tab) the header line's; with a semicolon or tab a decimal comma is read too.
    ``sign``: the convention of the file's levels (one of SIGNS). At most ``max_samples``
    rows (default MAX_SAMPLES) are read: the next one is refused before the rest of the
    stream is read. The rows are turned into numbers ``chunk_rows`` at a time; ``progress``
    (the rows read so far) is called after each chunk."""
    factor = check_sign(sign)
    cols = read_columns(
        stream,
        max_samples=max_samples,
        max_bytes=max_bytes,
        chunk_rows=chunk_rows,
        progress=progress,
    )
    return profile_from_arrays(
        cols[CHAINAGE],
        factor * cols[LEVEL],
        None if LEVEL_RIGHT not in cols else factor * cols[LEVEL_RIGHT],
        max_gap_m=max_gap_m,
    )


def read_columns(
    stream: BinaryIO,
    columns: Sequence[str] = COLUMNS,
    required: Sequence[str] = REQUIRED,
    *,
    max_samples: int | None = None,
    max_bytes: int = MAX_CSV_BYTES,
    chunk_rows: int = CHUNK_ROWS,
    progress: Callable[[int], None] | None = None,
    what: str = "recording",
) -> dict[str, np.ndarray]:
    """The numeric columns of a CSV stream, read as ``read_csv`` reads them (its header,
    delimiter, decimal comma, gzip, sample cap and progress), by column name; ``columns``
    the names the header may hold, ``required`` (the first: the chainage) those it must;
    ``what`` names the data in the messages. Raises RecordingError naming the column."""
    cap = MAX_SAMPLES if max_samples is None else max_samples
    lines = _text_lines(stream, max_bytes)
    try:
        delim, header, before = _header(lines, columns, required)
        comma = delim != ","
        width = len(header)
        reader = csv.reader(lines, delimiter=delim)
        parts: list[list[np.ndarray]] = []
        rows: list[list[str]] = []
        line_of: list[int] = []  # the file line of each row of the chunk (for the messages)
        n = 0  # rows in the chunks already converted
        for row in reader:
            if len(row) != width or not row[0].strip():
                if not row or all(not c.strip() for c in row):
                    continue
                if len(row) != width:
                    hint = ""
                    if delim == "," and len(row) > width:
                        hint = (
                            ": a decimal comma needs a semicolon or tab delimiter "
                            "(e.g. 12000,25;-1,5), or write the decimals with a point"
                        )
                    raise RecordingError(
                        header[min(len(row), width - 1)],
                        f"line {before + reader.line_num} has {len(row)} values, the header "
                        f"{width}{hint}",
                        n + len(rows),
                    )
            if n + len(rows) >= cap:
                raise RecordingError(
                    required[0],
                    f"more than {cap} samples, the most a {what} may hold: split the {what}",
                    cap,
                )
            rows.append(row)
            line_of.append(before + reader.line_num)
            if len(rows) == chunk_rows:
                parts.append(_numbers(header, rows, line_of, n, comma))
                n += len(rows)
                rows, line_of = [], []
                if progress is not None:
                    progress(n)
        if rows or not parts:
            parts.append(_numbers(header, rows, line_of, n, comma))
            n += len(rows)
            if progress is not None and rows:
                progress(n)
    except csv.Error as err:
        raise RecordingError(None, f"unreadable CSV: {err}") from None
    return {h: np.concatenate([p[j] for p in parts]) for j, h in enumerate(header)}


def _is_number(cell: str, decimal_comma: bool) -> bool:
    try:
        float(cell.replace(",", ".") if decimal_comma else cell)
    except ValueError:
        return False
    return True


def finite_column(
    column: str, values: Sequence[float], error: type[RecordingError] = RecordingError
) -> np.ndarray:
    """``values`` as a flat float array, every sample finite; else ``error(column, msg,
    row)`` naming the column (and the first bad sample)."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise error(column, "must be a list of numbers") from None
    if arr.ndim != 1:
        raise error(column, "must be a flat list of numbers")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise error(column, f"sample {bad[0]} is not a finite number", int(bad[0]))
    return arr


def _check_chainage(x: np.ndarray, max_gap_m: float) -> None:
    if x.size < 2:
        raise RecordingError(CHAINAGE, "needs at least two samples")
    if x.size > MAX_SAMPLES:
        raise RecordingError(CHAINAGE, f"{x.size} samples, more than {MAX_SAMPLES}")
    step = np.diff(x)
    back = np.flatnonzero(step <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise RecordingError(
            CHAINAGE,
            f"chainage must increase strictly: sample {i} ({x[i]:g} m) follows {x[i - 1]:g} m",
            i,
        )
    dx = float(np.median(step))
    if dx < MIN_SAMPLE_INTERVAL_M:
        raise RecordingError(
            CHAINAGE,
            f"median sample interval {dx:g} m is below {MIN_SAMPLE_INTERVAL_M:g} m: is the "
            "chainage in km? (chainage_m is in metres)",
        )
    if dx > MAX_SAMPLE_INTERVAL_M:
        raise RecordingError(
            CHAINAGE,
            f"median sample interval {dx:g} m is above {MAX_SAMPLE_INTERVAL_M:g} m: too coarse "
            f"for the D1 band (wavelengths down to {D1_MIN_WAVELENGTH_M:g} m)",
        )
    gaps = np.flatnonzero(step > max_gap_m)
    if gaps.size:
        i = int(gaps[0])
        raise RecordingError(
            CHAINAGE,
            f"gap of {step[i]:g} m between {x[i]:g} m and {x[i + 1]:g} m, longer than the "
            f"{max_gap_m:g} m allowed",
            i + 1,
        )
    if x[-1] - x[0] < MIN_LENGTH_M:
        raise RecordingError(
            CHAINAGE, f"covers {x[-1] - x[0]:g} m, less than the {MIN_LENGTH_M:g} m needed"
        )


def _check_level(column: str, y: np.ndarray) -> None:
    peak = float(np.max(np.abs(y)))
    if peak > MAX_LEVEL_MM:
        i = int(np.argmax(np.abs(y)))
        raise RecordingError(
            column,
            f"|level| reaches {peak:g} mm (sample {i}), above {MAX_LEVEL_MM:g} mm: is it in "
            "micrometres, or absolute heights? (the column is in mm)",
            i,
        )
    span = float(np.ptp(y))
    if 0.0 < span < MIN_LEVEL_RANGE_MM:
        raise RecordingError(
            column,
            f"the level varies by only {span:.3g} mm: is it in metres? (the column is in mm)",
        )
    if y.size >= 3:
        off = np.abs(y[1:-1] - 0.5 * (y[:-2] + y[2:]))
        if off.size and float(off.max()) > SPIKE_MM:
            i = int(np.argmax(off)) + 1  # the spike itself (its neighbours are off by half)
            raise RecordingError(
                column,
                f"spike at sample {i}: {y[i]:g} mm is {off[i - 1]:.3g} mm off its neighbours "
                f"(more than {SPIKE_MM:g} mm)",
                i,
            )


def profile_from_arrays(
    chainage_m: Sequence[float],
    longitudinal_level_mm: Sequence[float],
    longitudinal_level_right_mm: Sequence[float] | None = None,
    *,
    max_gap_m: float = MAX_GAP_M,
    sign: str = DEFAULT_SIGN,
) -> Profile:
    """A validated ``Profile`` (in ``STORED_SIGN``) from the column values, whose levels are
    signed as ``sign`` says (one of SIGNS); ``RecordingError`` naming the column."""
    if not (max_gap_m > 0 and math.isfinite(max_gap_m)):
        raise ValueError("max_gap_m must be a positive number")
    factor = check_sign(sign)
    x = finite_column(CHAINAGE, chainage_m)
    levels = {LEVEL: factor * finite_column(LEVEL, longitudinal_level_mm)}
    if longitudinal_level_right_mm is not None:
        levels[LEVEL_RIGHT] = factor * finite_column(LEVEL_RIGHT, longitudinal_level_right_mm)
    for col, y in levels.items():
        if y.size != x.size:
            raise RecordingError(col, f"{y.size} values, but {CHAINAGE} has {x.size}")
    _check_chainage(x, max_gap_m)
    for col, y in levels.items():
        _check_level(col, y)
    return Profile(x, levels[LEVEL], levels.get(LEVEL_RIGHT))
