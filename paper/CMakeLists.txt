# The paper is built by the `paper` target (pdflatex); it is not part of `all`.
