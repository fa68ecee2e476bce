"""The MLP's matrix products run on one BLAS thread and leave the caller's thread count as it was."""

import threading

import numpy as np

from app.perception import mlp
from app.perception.mlp import PixelMLP, single_thread_blas


def _model(seed: int = 0) -> PixelMLP:
    rng = np.random.default_rng(seed)
    sizes = [6, 16, 8, 3]
    return PixelMLP(["a", "b", "c"], rng.normal(size=6).astype(np.float32), (rng.random(6) + 0.5).astype(np.float32),
                    [rng.normal(size=(p, q)).astype(np.float32) for p, q in zip(sizes[:-1], sizes[1:])],
                    [rng.normal(size=q).astype(np.float32) for q in sizes[1:]])


def test_probabilities_match_the_plain_logits_softmax():
    model = _model()
    x = np.random.default_rng(1).normal(size=(5000, 6)).astype(np.float32)
    logits = model.logits(x).astype(np.float64)
    expected = np.exp(logits - logits.max(1, keepdims=True))
    expected /= expected.sum(1, keepdims=True)
    got = model.probabilities(x, batch=1024)
    assert got.shape == (5000, 3)
    np.testing.assert_allclose(got, expected, atol=1e-5)


def test_single_thread_blas_restores_the_thread_count_after_nested_and_concurrent_use():
    if mlp._BLAS is None:  # another BLAS: the context is a no-op
        with single_thread_blas():
            pass
        return
    get, _set = mlp._BLAS
    before = int(get())
    with single_thread_blas():
        assert int(get()) == 1
        with single_thread_blas():
            assert int(get()) == 1
        assert int(get()) == 1
    assert int(get()) == before

    barrier = threading.Barrier(2)
    inside = []

    def work():
        with single_thread_blas():
            barrier.wait()
            inside.append(int(get()))
            barrier.wait()

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert inside == [1, 1]
    assert int(get()) == before


def test_obstacle_max_keeps_every_obstacle_probability_of_either_model():
    base, learned = _model(0), _model(3)
    obstacle = np.array([False, True, False])  # "b" is the obstacle class
    both = mlp.ObstacleMaxMLP(base, learned, obstacle)
    x = np.random.default_rng(2).normal(size=(4000, 6)).astype(np.float32)
    p, pa, pb = both.probabilities(x), base.probabilities(x), learned.probabilities(x)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-5)
    assert both.classes == base.classes
    # the obstacle share is never below the learned model's, nor below the base model's when they agree on the
    # free classes' mix; the free classes keep the learned model's proportions
    assert (p[:, 1] >= pb[:, 1] - 1e-6).all()
    free_p, free_b = p[:, [0, 2]], pb[:, [0, 2]]
    np.testing.assert_allclose(free_p / free_p.sum(axis=1, keepdims=True) * free_b.sum(axis=1, keepdims=True),
                               free_b, atol=1e-5)
    where_base = pa[:, 1] > pb[:, 1]
    expected = pa[where_base, 1] / (pa[where_base, 1] + pb[where_base][:, [0, 2]].sum(axis=1))
    np.testing.assert_allclose(p[where_base, 1], expected, atol=1e-5)
    try:
        mlp.ObstacleMaxMLP(base, PixelMLP(["a", "c", "b"], base.mean, base.scale, base.weights, base.biases), obstacle)
    except ValueError:
        pass
    else:
        raise AssertionError("models with other class orders must be refused")
