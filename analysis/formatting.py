r"""Numbers as the report and the figures print them: a value with its error bar.

One convention everywhere (:func:`format_measurement`):

* the error has **two significant digits**, and the value is rounded to the same decimal
  place (its last digit at the error's second significant digit); rounding is half up on
  the decimal the number prints as (0.0996 -> 0.10, 0.125 -> 0.13);
* outside 10^-2 <= |x| < 10^4 (x the larger of |value| and error, after rounding) value and
  error share one power of ten: ``(1.234 ± 0.045)×10⁻⁴``;
* an error that is 0, None, NaN or infinite is no error bar: the value alone, with
  :data:`PLAIN_DIGITS` significant digits (never "± 0.00");
* a negative error is taken as its magnitude; a value that rounds to zero prints without a
  sign ("0.00 ± 0.51", not "-0.00").

Three renderings of the same digits (``style``):

``"text"``  plain Unicode, for captions and notes: ``0.982 ± 0.012``, ``(1.23 ± 0.45)×10⁻⁴``
``"html"``  HTML entities: ``0.982 &plusmn; 0.012``,
            ``(1.23 &plusmn; 0.45)&times;10<sup>&minus;4</sup>``
``"tex"``   matplotlib mathtext *without* the dollars (to sit inside a ``$...$`` label):
            ``0.982 \pm 0.012``, ``(1.23 \pm 0.45)\times10^{-4}``

:func:`format_value` prints a number without an error bar by the same rules,
:func:`format_like` a reference value (theory) to the decimals of a measurement's error,
:func:`format_ratio` a ratio without error (chi^2/dof), and :func:`format_z` a z-score (or
any difference over its error): one decimal below 10, none above.
"""
from __future__ import annotations

import math
from decimal import ROUND_HALF_UP, Decimal

__all__ = ["format_measurement", "format_value", "format_like", "format_ratio", "format_z",
           "STYLES", "PLAIN_DIGITS"]

STYLES = ("text", "html", "tex")
#: significant digits of a value printed without an error bar
PLAIN_DIGITS = 4
#: decimal exponents m with SCI_LOW < m < SCI_HIGH print without a power of ten
SCI_LOW, SCI_HIGH = -3, 4

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_PM = {"text": " ± ", "html": " &plusmn; ", "tex": r" \pm "}


def _finite_number(x) -> bool:
    """Is ``x`` a finite number (int, float, numpy scalar)?  None, NaN, ±inf: no."""
    if x is None:
        return False
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _decimal(x) -> Decimal:
    """The decimal a float prints as (its shortest repr), so that rounding is on what is seen."""
    return Decimal(repr(float(x)))


def _exponent(d: Decimal) -> int:
    """floor(log10 |d|) of a nonzero decimal."""
    return d.adjusted()


def _round_at(d: Decimal, place: int) -> Decimal:
    """``d`` rounded (half up) to a multiple of 10^place."""
    return d.quantize(Decimal(1).scaleb(place), rounding=ROUND_HALF_UP)


def _digits(d: Decimal, place: int) -> str:
    """``d`` (a multiple of 10^place) written with its last digit at 10^place, no "-0"."""
    if d.is_zero():
        d = abs(d)
    if place >= 0:
        return f"{int(d):d}"
    return f"{d:.{-place}f}"


def _power(m: int, style: str) -> str:
    if style == "html":
        return f"&times;10<sup>{str(m).replace('-', '&minus;')}</sup>"
    if style == "tex":
        return rf"\times10^{{{m}}}"
    return "×10" + str(m).translate(_SUPERSCRIPT)


def _check_style(style: str) -> None:
    if style not in STYLES:
        raise ValueError(f"style={style!r} is invalid: valid are {', '.join(STYLES)}")


def _non_finite(value, style: str) -> str:
    if value is None:
        return "n/a"
    v = float(value)
    if math.isnan(v):
        return "nan"
    sign = "-" if v < 0 else ""
    return sign + {"text": "∞", "html": "&infin;", "tex": r"\infty"}[style]


def format_value(value, digits: int = PLAIN_DIGITS, style: str = "text") -> str:
    """``value`` with ``digits`` significant digits, a power of ten outside 10^-2 <= |x| < 10^4.

    None prints as "n/a", NaN as "nan", infinities as ∞.  Examples (text):
    1.51162 -> "1.512", 1759.0 -> "1759", 0.000123456 -> "1.235×10⁻⁴", 0 -> "0".
    """
    _check_style(style)
    if not _finite_number(value):
        return _non_finite(value, style)
    d = _decimal(value)
    if d.is_zero():
        return "0"
    place = _exponent(d) - (digits - 1)
    d = _round_at(d, place)
    m = _exponent(d)
    place = m - (digits - 1)  # 9.9996 -> 10.00: the rounded number's own place
    if SCI_LOW < m < SCI_HIGH:
        return _digits(_round_at(d, place), place)
    return _digits(_round_at(d.scaleb(-m), -(digits - 1)), -(digits - 1)) + _power(m, style)


def format_measurement(value, error, style: str = "text") -> str:
    """``value ± error`` with two significant digits of the error (module docstring).

    Examples (text): (0.98234, 0.01234) -> "0.982 ± 0.012"; (1.5, 0.0996) -> "1.50 ± 0.10";
    (-3.14159, 0.5) -> "-3.14 ± 0.50"; (0.03, 0.51) -> "0.03 ± 0.51";
    (1.234e-4, 4.5e-6) -> "(1.234 ± 0.045)×10⁻⁴"; (12345.6, 230) -> "(1.235 ± 0.023)×10⁴";
    (0.65, 0) -> "0.6500"; (0.65, None) -> "0.6500".
    """
    _check_style(style)
    if not _finite_number(error):
        return format_value(value, style=style)
    if not _finite_number(value):
        return _non_finite(value, style)
    e = abs(_decimal(error))
    if e.is_zero():
        return format_value(value, style=style)
    place = _exponent(e) - 1               # the error's second significant digit
    e = _round_at(e, place)
    place = _exponent(e) - 1               # 0.0996 -> 0.10: two digits of the rounded error
    e = _round_at(e, place)
    v = _round_at(_decimal(value), place)
    m = max(_exponent(e), _exponent(v) if not v.is_zero() else _exponent(e))
    pm = _PM[style]
    if SCI_LOW < m < SCI_HIGH:
        return _digits(v, place) + pm + _digits(e, place)
    p = place - m
    body = _digits(_round_at(v.scaleb(-m), p), p) + pm + _digits(_round_at(e.scaleb(-m), p), p)
    return f"({body})" + _power(m, style)


def format_like(value, error, style: str = "text") -> str:
    """``value`` (a reference: theory, a fit) rounded like a measurement of ``error``: to
    the decimal place of the error's second significant digit, so that it lines up with
    ``format_measurement(measured, error)``; without a usable error, :func:`format_value`.

    Example: (0.99951, 0.063) -> "1.000"; (0.96732, 0.055) -> "0.967".
    """
    _check_style(style)
    if not _finite_number(error) or error == 0 or not _finite_number(value):
        return format_value(value, style=style)
    e = abs(_decimal(error))
    place = _exponent(_round_at(e, _exponent(e) - 1)) - 1
    v = _round_at(_decimal(value), place)
    m = _exponent(v) if not v.is_zero() else place
    if SCI_LOW < m < SCI_HIGH:
        return _digits(v, place)
    p = place - m
    return _digits(_round_at(v.scaleb(-m), p), p) + _power(m, style)


def format_ratio(x, style: str = "text") -> str:
    """A dimensionless ratio without an error bar (chi^2 per degree of freedom, a
    measured/theory ratio): two decimals below 1 in magnitude ("0.04", "0.00" for a
    vanishing chi^2), else three significant digits ("3.23", "12.3", "1230")."""
    _check_style(style)
    if not _finite_number(x):
        return _non_finite(x, style)
    if abs(float(x)) < 1:
        text = f"{float(x):.2f}"
        return "0.00" if float(text) == 0 else text
    return format_value(x, 3, style=style)


def format_z(z, style: str = "text") -> str:
    """A z-score (a difference over its error): "+1.3", "-0.4", "+12", "+340"; "" for None.

    One decimal while |z| < 10 (an error known to two digits makes z good to about 0.1),
    an integer above; a z that rounds to zero prints "0.0" (no sign).  NaN prints "nan".
    """
    _check_style(style)
    if z is None:
        return ""
    z = float(z)
    if not math.isfinite(z):
        return _non_finite(z, style)
    text = f"{z:+.1f}" if abs(z) < 9.95 else f"{z:+.0f}"
    if float(text) == 0:
        return "0.0"
    if style != "text" and text.startswith("-"):
        text = ("&minus;" if style == "html" else "-") + text[1:]
    return text
