"""The Users menu's other users' meanings: pick one user, the users nearest to me (once a few are
taught), none; what is chosen is told and shown in the user's status tooltip."""

import pytest
from PySide6.QtWidgets import QInputDialog
from test_shared_meanings import MEANINGS, SENSORS, _examples, _teach

from gui_helpers import FakeClock, make_window
from interpret.shared_meanings import NEAREST_MIN_EXAMPLES, PriorChoice, PriorMeanings
from interpret.store import MeaningStore


@pytest.fixture
def window(qtbot, vision4g, isolated_paths):
    settings, data_dir = isolated_paths
    with MeaningStore(data_dir / "meanings.sqlite") as store:
        for user, seed in (("ana", 1), ("cy", 2)):
            for example in _examples(vision4g, user, 8, seed):
                store.add_example(user, example)
    settings.setValue("teach/user", "bea")
    return make_window(qtbot, vision4g, FakeClock(), isolated_paths)


def _actions(window) -> dict:
    window.teach.update_prior_actions()  # as the Users menu does when it opens
    users = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Users")
    return {a.text().replace("&", "").split(" (")[0]: a for a in users.actions() if a.text()}


def test_the_users_menu_starts_from_a_user_then_the_nearest_then_none(window, qtbot, vision4g, monkeypatch):
    teaching = window.editor.teaching
    told = []
    window.teach.message.connect(told.append)
    actions = _actions(window)
    assert actions["Start from another user's meanings…"].isEnabled()
    assert not actions["Start from the users nearest to me"].isEnabled()  # nothing taught yet
    assert not actions["Use no other user's meanings"].isEnabled()

    offered = []

    def pick(parent, title, label, items, current, editable):
        offered.extend(items)
        return "ana (24 meanings)", True

    monkeypatch.setattr(QInputDialog, "getItem", pick)
    actions["Start from another user's meanings…"].trigger()
    qtbot.waitUntil(lambda: teaching.prior is not None and not teaching.loading)
    assert offered == ["ana (24 meanings)", "cy (24 meanings)"]
    assert teaching.prior == PriorChoice("user", ("ana",)) and isinstance(teaching.interpreter, PriorMeanings)
    label = window._status_labels["user"]
    assert "(+ ana)" in label.text()
    assert "0 meanings" in label.toolTip() and "Starting from ana's meanings (24 meanings)" in label.toolTip()
    assert any("Starting from ana's meanings" in text for text in told)

    for k in range(NEAREST_MIN_EXAMPLES):  # bea means what cy means
        sensor = SENSORS[k % len(SENSORS)]
        joint, rad = MEANINGS["cy"][sensor]
        _teach(window.editor, vision4g, sensor, joint, 0.6 * rad)
    actions = _actions(window)
    assert actions["Start from the users nearest to me"].isEnabled()
    actions["Start from the users nearest to me"].trigger()
    qtbot.waitUntil(lambda: teaching.prior is not None and teaching.prior.how == "nearest" and not teaching.loading,
                    timeout=20000)
    assert teaching.prior.users == ("cy",)
    assert any(text.startswith("Errors on your latest 5 taught meanings") and "Starting from cy" in text
               for text in told)
    assert "the nearest users' meanings: cy (" in window._status_labels["user"].toolTip()

    actions = _actions(window)
    assert actions["Use no other user's meanings"].isEnabled()
    assert "(now cy)" in actions["Use no other user's meanings"].text()
    actions["Use no other user's meanings"].trigger()
    qtbot.waitUntil(lambda: teaching.prior is None and not teaching.loading)
    assert not isinstance(teaching.interpreter, PriorMeanings) and teaching.interpreter.n_examples == 5
    assert "(+" not in window._status_labels["user"].text()
