"""asvrl: learning-based control of autonomous surface vessels that collect floating waste."""

__version__ = "0.1.0"
