"""The one place where text becomes C: escaped string literals, sanitized comments, names.

Every template renders through :func:`environment`, which registers the filters
``c_comment`` and ``c_string`` and a ``finalize`` hook that refuses any plain string that
is not a C token (identifier, number, version): user text (scenario names, descriptions,
file paths) can only reach a generated file through one of the two filters.
"""

from __future__ import annotations

import functools
import re
from typing import Any

from rpfc.errors import DesignError

__all__ = [
    "C_RESERVED",
    "GENERATED_FILE_STEMS",
    "CSafe",
    "c_comment",
    "c_string",
    "check_c_name",
    "check_symbols",
    "declared_symbols",
    "environment",
    "include_guard",
]

#: Longest comment text kept (characters); the rest is cut and marked with "...".
COMMENT_LIMIT = 2000
#: Longest string literal kept (bytes): the longest a C99 compiler must accept.
LITERAL_LIMIT = 4095

# Characters kept in a comment: letters, digits, space and punctuation that cannot open
# or close a comment (/ *), start a trigraph (?), continue a line (\) or leave the line.
_COMMENT_KEEP = re.compile(r"[A-Za-z0-9 _.,:;=+\-()\[\]{}'!#%&<>@$^|~]")
# A plain (unfiltered) value may only be C tokens: identifiers, numbers, flags, versions,
# separated by ", " (a row of literals).
_TOKEN = re.compile(r"[A-Za-z0-9_.+\-, ]*")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")

#: C99/C11/C23 keywords and the standard library names an export must not shadow.
C_RESERVED = frozenset(
    " ".join(
        (
            "auto break case char const continue default do double else enum extern float for",
            "goto if inline int long register restrict return short signed sizeof static",
            "struct switch typedef union unsigned void volatile while _Alignas _Alignof",
            "_Atomic _Bool _Complex _Generic _Imaginary _Noreturn _Static_assert",
            "_Thread_local alignas alignof bool constexpr false nullptr static_assert",
            "thread_local true typeof typeof_unqual main abort exit atexit malloc calloc",
            "realloc free printf fprintf sprintf snprintf puts putchar getchar scanf memcpy",
            "memmove memset memcmp strlen strcpy strncpy strcmp strcat errno assert time",
            "clock rand srand signal raise system getenv stdin stdout stderr FILE NULL EOF",
            "size_t isfinite isnan isinf fabs fabsf sqrt sqrtf sin sinf cos cosf tan tanf",
            "asin asinf acos acosf atan atanf atan2 atan2f sinh cosh tanh exp expf log logf",
            "log10 log2 pow powf floor floorf ceil ceilf round fmod fmin fmax hypot cbrt",
            "trunc nan",
        )
    ).split()
)

#: Names of files an export writes besides ``NAME.c``/``NAME.h`` (and their targets).
GENERATED_FILE_STEMS = frozenset(
    {"example_main", "example", "Makefile", "CMakeLists", "semihost", "startup"}
)


#: The file-scope identifiers of the generated files that do not carry the export's name:
#: the helpers, constants, macros and typedefs of ``NAME.c``, the examples, ``baremetal/``
#: and the replay harness of :mod:`rpfc.codegen.firmware` (kept complete by a test that
#: scans the rendered templates). A name whose public symbols hit one is refused.
INTERNAL_SYMBOLS = frozenset(
    " ".join(
        (
            "real gains_ptr G FINITE MASS GRAVITY ARM CL CD TAN_MAX_TILT MIN_THRUST MAX_THRUST",
            "OMEGA_SQ_MIN OMEGA_SQ_MAX BOUND_TOL law law_applied law_translational",
            "law_translational_applied law_rotational law_rotational_applied split_state",
            "state_status attitude_command limit_force priority_mixer gave_up loop_reset",
            "loop_finite loops_init gain_ok A B C X main fault semihost_call semihost_puts",
            "semihost_exit semihost_hex semihost_int Reset_Handler RPFC_SEMIHOST_H put_real",
            "vectors plant_step plant_derivative paint_stack stack_used PAINT PAINT_WORDS ZC FD",
            "PAR PAR_ X0 put_double",
        )
    ).split()
)

_DECL = re.compile(
    r"^(?:#define\s+(\w+)|typedef\b[^;{]*?(\w+)\s*;|}\s*(\w+)\s*;|"
    r"(?:(?:static|extern|const|unsigned|volatile|int|void|long|float|double|char|\w+_t|\w+)"
    r"[\s*]+)+(\w+)\s*[(\[=;])",
    re.M,
)


def declared_symbols(text: str) -> set[str]:
    """The file-scope identifiers a generated C file declares (macros, typedefs,
    functions, objects): every declaration the templates write starts in column 0."""
    return {next(g for g in m.groups() if g) for m in _DECL.finditer(text)}


def include_guard(name: str) -> str:
    """An include guard unique per name, also between names that differ only in case:
    ``NAME_H_`` and the hex mask of the lower-case letters.

    Examples
    --------
    >>> include_guard("ab"), include_guard("AB"), include_guard("Ab")
    ('AB_H_3', 'AB_H_0', 'AB_H_2')
    """
    mask = sum(1 << i for i, c in enumerate(name) if c.islower())
    return f"{name.upper()}_H_{mask:X}"


def check_symbols(
    name: str, texts: dict[str, str], tables: list[str], option: str = "name"
) -> None:
    """Refuse ``name`` when a public symbol of the export (declared in ``NAME.h``, or a gain
    table ``name_TABLE`` of ``NAME.c``) is a C keyword or library name, or also a symbol the
    export declares for itself (:data:`INTERNAL_SYMBOLS`, or found in another file).

    Examples
    --------
    >>> h = "#define LOOP_NX 6\\nint loop_reset(void);\\n"
    >>> check_symbols("loop", {"loop.h": h, "loop.c": ""}, [])
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: name 'loop' makes the generated symbol 'loop_reset' clash ...
    """
    header = f"{name}.h"
    public = declared_symbols(texts.get(header, "")) | {f"{name}_{t}" for t in tables}
    own = set(INTERNAL_SYMBOLS)
    for fname, text in texts.items():
        if fname != header:
            own |= declared_symbols(text) - public
    for sym in sorted(public):
        if sym in own or sym in C_RESERVED:
            raise DesignError(
                f"{option} {name!r} makes the generated symbol {sym!r} clash with a symbol "
                "the export declares for itself or with C; choose another --name"
            )


class CSafe(str):
    """Text already escaped for C (returned by the filters; passed through unchanged)."""


def c_comment(text: Any, indent: str = " * ") -> CSafe:
    """``text`` made safe inside a ``/* ... */`` comment: one sanitized line per input line.

    Characters outside a conservative allow-list (among them ``*``, ``/``, ``?``, ``\\``,
    quotes, control and non-ASCII characters) become ``_``; line breaks continue the
    comment on a new line starting with ``indent``; text beyond :data:`COMMENT_LIMIT`
    characters is cut.

    Examples
    --------
    >>> c_comment("x */ int injected = 42; /* y")
    'x __ int injected = 42; __ y'
    >>> c_comment("a\\nb??/\\\\", indent=" *   ")
    'a\\n *   b____'
    """
    s = str(text)
    if len(s) > COMMENT_LIMIT:
        s = s[:COMMENT_LIMIT] + "..."
    lines = re.split(r"\r\n|[\r\n\x0b\x0c\x85\u2028\u2029]", s)
    clean = ["".join(c if _COMMENT_KEEP.fullmatch(c) else "_" for c in line) for line in lines]
    return CSafe(("\n" + indent).join(clean))


def c_string(text: Any, limit: int = LITERAL_LIMIT) -> CSafe:
    """``text`` as a C string literal (with the quotes) holding its UTF-8 bytes exactly.

    At most ``limit`` bytes are kept (cut at a character boundary): a strict C99
    compiler warns about longer literals (C99 5.2.4.1: 4095 characters).

    Printable ASCII stays readable; ``"``, ``\\`` and ``?`` (trigraphs) are escaped; every
    other byte becomes a three-digit octal escape (never ``\\x``, which would swallow a
    following hex digit).

    Examples
    --------
    >>> print(c_string('say "hi"\\n??/'))
    "say \\"hi\\"\\012\\?\\?/"
    >>> print(c_string("é"))
    "\\303\\251"
    """
    raw = str(text).encode("utf-8", "surrogatepass")
    if len(raw) > limit:
        cut = limit
        while cut > 0 and raw[cut] & 0xC0 == 0x80:  # not inside a multi-byte character
            cut -= 1
        raw = raw[:cut]
    out = ['"']
    for b in raw:
        ch = chr(b)
        if ch in '"\\?':
            out.append("\\" + ch)
        elif 0x20 <= b < 0x7F:
            out.append(ch)
        else:
            out.append(f"\\{b:03o}")
    out.append('"')
    return CSafe("".join(out))


def check_c_name(name: Any, option: str = "name") -> str:
    """Return ``name`` if it is a usable export name, else raise naming ``option``.

    A name must be a whole C identifier (no trailing newline), at most 31 characters,
    not a C keyword or a C library name (:data:`C_RESERVED`), not reserved to the
    implementation (leading ``__`` or ``_`` + capital) and not the stem of another
    generated file (:data:`GENERATED_FILE_STEMS`).

    Examples
    --------
    >>> check_c_name("di")
    'di'
    >>> check_c_name("foo\\n")
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: name must be a C identifier (letters, digits, _; ...
    >>> check_c_name("example_main")
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: name 'example_main' is the name of another generated ...
    """
    if not isinstance(name, str) or not _IDENT.fullmatch(name):
        raise DesignError(
            f"{option} must be a C identifier (letters, digits, _; not starting with a "
            f"digit; --name), got {name!r}"
        )
    if len(name) > 31:
        raise DesignError(f"{option} must be at most 31 characters (--name), got {len(name)}")
    if name in C_RESERVED or name.lower() in {"c", "h"}:
        raise DesignError(
            f"{option} {name!r} is a C keyword or C library name; choose another --name"
        )
    if name.startswith("_"):  # C99 7.1.3: _x at file scope; the macros would be _X_...
        raise DesignError(
            f"{option} {name!r} is reserved to the C implementation (a leading underscore: "
            "its functions at file scope, its macros and include guard as _ and a capital "
            "letter); choose another --name"
        )
    if name in GENERATED_FILE_STEMS or name.lower() in {s.lower() for s in GENERATED_FILE_STEMS}:
        raise DesignError(
            f"{option} {name!r} is the name of another generated file; choose another --name"
        )
    return name


def _finalize(value: Any) -> Any:
    """Every ``{{ }}`` value: escaped text and non-strings pass; a plain string must be tokens."""
    if isinstance(value, str) and not isinstance(value, CSafe) and not _TOKEN.fullmatch(value):
        raise DesignError(
            f"unescaped text {value[:60]!r} reached a C template; pass it through "
            "c_comment or c_string"
        )
    return value


@functools.lru_cache(maxsize=1)
def environment() -> Any:
    """The Jinja2 environment of the C templates, with the C filters registered (one per
    process: its templates are compiled once, not on every export)."""
    try:
        import jinja2
    except ImportError as exc:  # pragma: no cover - jinja2 is a dependency
        raise DesignError("C export needs Jinja2: pip install jinja2") from exc
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("rpfc.codegen", "templates"),
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
        autoescape=False,  # HTML escaping is wrong for C; _finalize guards instead
        finalize=_finalize,
    )
    env.filters["c_comment"] = c_comment
    env.filters["c_string"] = c_string
    return env
