"""Limits on numbers in model files and options (docs/model-format.md, "Limits"), in a
module of their own so that the command line can check options without loading pydantic."""

#: largest magnitude of any number in a model file or option (far beyond any stiffness or
#: modulus), and smallest besides 0 (far below any length, area or ball constant)
MAX_MAGNITUDE = 1e30
MIN_MAGNITUDE = 1e-30

#: highest frequency of a response (``machdyn frf --fmax``, Hz): far above the structural
#: modes of any machine tool (a few kHz; a spindle's tens of kHz)
MAX_FREQUENCY_HZ = 1e6
