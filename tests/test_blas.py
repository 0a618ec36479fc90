"""The engine's dense algebra runs on one BLAS thread (a second one made a 0.2 ms solve 30-90 ms on shared cores),
whether the pinning comes before the BLAS libraries load (the command line) or after (library use)."""
import json
import os
import subprocess
import sys

import pytest

PROBE = ("import json; from threadpoolctl import threadpool_info; "
         "print(json.dumps([i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas']))")


@pytest.mark.parametrize("order", [
    "from samara_nlp.numerics import single_threaded_blas; single_threaded_blas(); import numpy, scipy.sparse.linalg",
    "import numpy; from samara_nlp.numerics import single_threaded_blas; single_threaded_blas(); import scipy.linalg",
    "import numpy; import samara_nlp.numerics.linalg; import scipy.sparse.linalg",
])
def test_one_blas_thread(order):
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "SAMARA_NLP_BLAS_THREADS")}
    out = subprocess.run([sys.executable, "-c", f"{order}; {PROBE}"], env=env, capture_output=True, text=True,
                         check=True)
    threads = json.loads(out.stdout.strip().splitlines()[-1])
    assert threads and all(t == 1 for t in threads), threads
