"""The paper's reference case run end to end: run → upscale → fit → records, figures and the
page docs/reproduction.md (``bedload reproduce``; docs/reproduction.md says what it shows)."""

from bedload.reproduction.cases import CASES, PAPER_VALUES, PaperValue, ReproductionCase
from bedload.reproduction.pipeline import reproduce

__all__ = ["CASES", "PAPER_VALUES", "PaperValue", "ReproductionCase", "reproduce"]
