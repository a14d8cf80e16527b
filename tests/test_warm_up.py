"""The background load of the certificate's compiled kernels (core/certify/warm_up.py): its calls
are valid (an error there would be dropped silently and the optimisation lost), and the thread
ends."""

from slosh_cli.core.certify import warm_up


def test_the_warm_up_calls_run_without_error():
    warm_up._load()  # raises if a kernel's signature or a model's constructor moved


def test_the_warm_up_thread_finishes():
    thread = warm_up.start()
    thread.join(timeout=120)
    assert thread.daemon and not thread.is_alive()
