"""The population model: seeded per subject, independent of how the subjects are chunked,
and its draws follow the documented log-normal spreads."""

import numpy as np
import pytest

from aeroguide.realism import SubjectPopulation
from aeroguide.realism.population import (
    POPULATION_TRAITS,
    PopulationModel,
    draw_members,
    member_seed,
    member_subject,
)


def _log_factors(members) -> np.ndarray:
    t = [m.traits for m in members]
    cols = [[m.pace_factor for m in members]]
    cols += [[getattr(x, f"{name}_factor") for x in t] for name in POPULATION_TRAITS[1:]]
    return np.log(np.array(cols).T)


def test_reproducible_and_independent_of_chunking():
    m = PopulationModel()
    whole = draw_members(m, seed=3, indices=range(12))
    assert whole == draw_members(m, seed=3, indices=range(12))
    chunks = [draw_members(m, 3, range(a, min(a + 5, 12))) for a in range(0, 12, 5)]
    assert [x for c in chunks for x in c] == whole
    assert draw_members(m, 3, [7]) == [whole[7]]  # one subject alone: the same person
    assert [x.index for x in whole] == list(range(1, 13))
    assert draw_members(m, 4, range(12)) != whole


def test_subject_i_owns_the_i_th_spawned_sequence():
    for n in (1, 5, 40):
        children = np.random.SeedSequence(11).spawn(n)
        for i in range(n):
            assert (
                member_seed(11, i).generate_state(4).tolist()
                == children[i].generate_state(4).tolist()
            )
    # the traits stream is that sequence's first child
    first = np.random.SeedSequence(11).spawn(3)[2].spawn(1)[0]
    rng = np.random.default_rng(first)
    z = rng.standard_normal(len(POPULATION_TRAITS))
    m = draw_members(PopulationModel(), 11, [2])[0]
    sigma = np.array([getattr(PopulationModel(), t) for t in POPULATION_TRAITS])
    assert _log_factors([m])[0] == pytest.approx(sigma * z, rel=1e-12)


def test_draws_follow_the_documented_spreads():
    """ln(factor) ~ N(0, σ²) per trait: sample mean and std of 4000 subjects (standard error
    of the std about σ/√(2n) ≈ 1.1 % of σ; tolerance 5 %)."""
    model = PopulationModel()
    x = _log_factors(draw_members(model, 0, range(4000)))
    sigma = np.array([getattr(model, t) for t in POPULATION_TRAITS])
    assert x.std(axis=0, ddof=1) == pytest.approx(sigma, rel=0.05)
    assert np.all(np.abs(x.mean(axis=0)) < 4 * sigma / np.sqrt(4000))
    # independent traits: no sample correlation beyond ~4 standard errors (1/√n)
    c = np.corrcoef(x.T)
    assert np.max(np.abs(c - np.eye(len(sigma)))) < 4 / np.sqrt(4000)


def test_zero_spread_is_the_nominal_subject():
    zero = PopulationModel(**{t: 0.0 for t in POPULATION_TRAITS})
    m = draw_members(zero, 5, [0])[0]
    nominal = SubjectPopulation()
    s = member_subject(m, nominal, v_bar=0.1, gamma_xy_norm=3.0)
    assert (s.m_h, s.b_h, s.v_target, s.tau_keep) == pytest.approx(
        (nominal.m_h, 30.0, 0.1, nominal.tau_keep)  # b_H = ‖γ‖ / v̄ (tab:damping_summary)
    )
    assert s.step_frequency == pytest.approx(nominal.step_frequency_ref * np.sqrt(0.1 / 1.3))


def test_pace_sets_the_target_speed_not_the_damping():
    m = draw_members(PopulationModel(pace=0.2), 1, [0])[0]
    s = member_subject(m, SubjectPopulation(), v_bar=0.2, gamma_xy_norm=3.0)
    assert s.v_target == pytest.approx(0.2 * m.pace_factor)
    assert s.b_h == pytest.approx(15.0 * m.traits.b_h_factor)


@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_bad_index_is_refused(bad):
    with pytest.raises(ValueError, match="subject index"):
        draw_members(PopulationModel(), 0, [bad])


def test_bad_spread_names_the_field():
    with pytest.raises(ValueError, match="b_h"):
        PopulationModel(b_h=-0.1)
