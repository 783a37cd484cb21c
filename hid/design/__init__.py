"""hid.design: gain limits, feedforward, delay robustness and hybrid-loop bounds.

Entry points: :func:`hid.design.design.design` (``hid design``), the design file
(:mod:`hid.design.designfile`), and the building blocks in the submodules.
"""

from hid.design.design import DesignResult, SchemeDesign, design
from hid.design.designfile import DesignFile, check_params_match, read_design, write_design

__all__ = ["design", "DesignResult", "SchemeDesign", "DesignFile", "read_design",
           "write_design", "check_params_match"]
