"""A 5x7 pixel font for printable ASCII, drawn into NumPy masks.

Contact sheets need labels, and a font file or a text library would be a
dependency (and a different picture on every machine) for a few words
under a sphere. The classic LCD-controller glyphs are enough: each glyph
is five columns of seven bits, bit 0 the top row. Characters outside
printable ASCII are drawn as '?'.
"""

from __future__ import annotations

import numpy as np

GLYPH_W, GLYPH_H = 5, 7
ADVANCE = GLYPH_W + 1   # one blank column between characters
LINE = GLYPH_H + 2      # one line of text with a blank row above and below

_FIRST = 0x20
_COLUMNS = bytes.fromhex(
    "0000000000" "00005f0000" "0007000700" "147f147f14" "242a7f2a12"  # space ! " # $
    "2313086462" "3649552250" "0005030000" "001c224100" "0041221c00"  # % & ' ( )
    "14083e0814" "08083e0808" "0050300000" "0808080808" "0060600000"  # * + , - .
    "2010080402" "3e5149453e" "00427f4000" "4261514946" "2141454b31"  # / 0 1 2 3
    "1814127f10" "2745454539" "3c4a494930" "0171090503" "3649494936"  # 4 5 6 7 8
    "064949291e" "0036360000" "0056360000" "0814224100" "1414141414"  # 9 : ; < =
    "0041221408" "0201510906" "3249794136" "7e1111117e" "7f49494936"  # > ? @ A B
    "3e41414122" "7f4141221c" "7f49494941" "7f09090901" "3e4149497a"  # C D E F G
    "7f0808087f" "00417f4100" "2040413f01" "7f08142241" "7f40404040"  # H I J K L
    "7f020c027f" "7f0408107f" "3e4141413e" "7f09090906" "3e4151215e"  # M N O P Q
    "7f09192946" "4649494931" "01017f0101" "3f4040403f" "1f2040201f"  # R S T U V
    "3f4038403f" "6314081463" "0708700807" "6151494543" "007f414100"  # W X Y Z [
    "0204081020" "0041417f00" "0402010204" "4040404040" "0001020400"  # \ ] ^ _ `
    "2054545478" "7f48444438" "3844444420" "384444487f" "3854545418"  # a b c d e
    "087e090102" "0c5252523e" "7f08040478" "00447d4000" "2040443d00"  # f g h i j
    "7f10284400" "00417f4000" "7c04180478" "7c08040478" "3844444438"  # k l m n o
    "7c14141408" "081414187c" "7c08040408" "4854545420" "043f444020"  # p q r s t
    "3c4040207c" "1c2040201c" "3c4030403c" "4428102844" "0c5050503c"  # u v w x y
    "4464544c44" "0008364100" "00007f0000" "0041360800" "0804081008"  # z { | } ~
)
_GLYPHS = np.unpackbits(np.frombuffer(_COLUMNS, np.uint8).reshape(-1, GLYPH_W, 1), axis=2,
                        bitorder="little")[:, :, :GLYPH_H].transpose(0, 2, 1).astype(bool)


def glyph(char: str) -> np.ndarray:
    """The (7, 5) mask of one character."""
    code = ord(char)
    if not _FIRST <= code < _FIRST + len(_GLYPHS):
        code = ord("?")
    return _GLYPHS[code - _FIRST]


def text_width(text: str, scale: int = 1) -> int:
    """Pixels a line of text takes, without the trailing blank column."""
    return max(len(text) * ADVANCE - 1, 0) * scale


def text_mask(text: str, scale: int = 1) -> np.ndarray:
    """A (7 scale, width) boolean mask of one line of text, each font pixel scale x scale."""
    mask = np.zeros((GLYPH_H, max(len(text) * ADVANCE - 1, 0)), bool)
    for i, char in enumerate(text):
        mask[:, i * ADVANCE:i * ADVANCE + GLYPH_W] = glyph(char)
    return np.kron(mask, np.ones((scale, scale), bool)) if scale > 1 else mask


def fit(text: str, width: int, scale: int = 1) -> str:
    """The text, shortened with a trailing '~' when it is wider than ``width`` pixels."""
    if text_width(text, scale) <= width:
        return text
    keep = max((width // scale + 1) // ADVANCE - 1, 0)
    return text[:keep] + "~" if keep else ""


def draw_text(image: np.ndarray, text: str, y: int, x: int, color, scale: int = 1) -> None:
    """Paint text into an (H, W, 3) image with its top-left corner at (y, x), clipped to the image."""
    mask = text_mask(text, scale)
    h, w = mask.shape
    y0, x0 = max(y, 0), max(x, 0)
    y1, x1 = min(y + h, image.shape[0]), min(x + w, image.shape[1])
    if y1 <= y0 or x1 <= x0:
        return
    region = image[y0:y1, x0:x1]
    region[mask[y0 - y:y1 - y, x0 - x:x1 - x]] = color
