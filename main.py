"""touchmotion: teaching-by-touching motion editor.  ``python main.py --help`` lists the commands."""

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small solves (ridge) are ~10x slower with BLAS threads

from sim.gl_backend import choose_gl_backend

choose_gl_backend()  # before anything imports mujoco

from app.cli.main import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
