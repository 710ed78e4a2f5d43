"""Teaching, Qt-free: the current user, their interpreter built from the meaning store, and
touch-meaning provision mode (thesis 4.2), the pedal protocol.

Provision mode: on pedal down the keyframe goes back to the posture it had before the last touch;
the user shows the intended posture (sliders, or powered-off limbs on a robot); on pedal up the
example (that touch, its context, shown posture - posture before) is committed to the store and
the shown posture stays as the keyframe (thesis footnote 3).  ``remember`` (the thesis RecPoint)
stores the same example without the mode.

Alternatives (issue 29): in provision, ``next_alternative`` shows the interpreter's next most
likely meaning of the touch (``alternatives`` of interpret.local_meaning; up to ``ALTERNATIVES``),
then the posture before the touch again, round and round; leaving provision keeps what is on
show, so an alternative kept unchanged is taught as a pick (``via`` "pick") at the cost of the
taps, and the sliders stay for when none fits.  ``actions`` counts what the session cost the
user against sliders (app.core.action_counts).

A meaning the store cannot take (a full disk, a database gone read-only) is used at once, kept by
the store as pending, and retried with every later teaching; the user is told.  A database that
cannot be used at all gives a store in memory: meanings last for the session (``available`` is
False).  Each user's interpreter method (``interpret.methods``) is built from the stored examples,
so switching the method is immediate.

A user may start from other users' meanings (``choose_prior``, remembered per user and robot in
the store): their examples become a prior (interpret.shared_meanings.PriorMeanings) that answers
the touches the user has not taught and steps aside where the user's own examples disagree; they
are never the user's own examples (not stored, exported or counted for them).  ``rank_nearest``
finds the users whose meanings best predict the user's own.

Events:
    mode_changed(bool)      provision mode entered (True) or left
    user_changed(str)       another user, or the same user with another method
    counts_changed()        touches or taught examples changed
    taught(example)         a meaning was taught (stored, or pending when the store failed)
    alternative_shown(int, int)  alternative k of n is on show (k = -1: the posture before the touch)
    message(str)            something to tell the user
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.core.action_counts import ActionCounts
from app.core.state import EditorState
from interpret.interpreter_cache import Built, InterpreterCache
from interpret.methods import METHODS, make
from interpret.robot_options import robot_options
from interpret.shared_meanings import NEAREST_MIN_EXAMPLES, NearestRanking, PriorChoice, PriorMeanings, rank_nearest
from interpret.store import Example, MeaningStore, MeaningStoreError, SkippedRow
from interpret.taught_example import meanings
from robot.events import Event
from robot.touch import TouchPattern

DEFAULT_USER = "default"
DEFAULT_METHOD = "default"
ALTERNATIVES = 3  # the other meanings offered for a wrong touch
PEDAL_TAP_S = 0.35  # a pedal press this short that changed nothing is a tap: the next alternative


@dataclass
class TeachingCounts:
    """This session's touches and taught meanings, in order (the Fig. 4.15 curve), with the user's
    actions by touch and what the same edits cost with sliders (``ActionCounts``) at each."""

    touches: int = 0
    taught: int = 0
    # (touches, taught, actions by touch, actions with sliders) after each event
    history: list[tuple[int, int, int, int]] = field(default_factory=list)

    def record(self, actions: ActionCounts) -> None:
        self.history.append((self.touches, self.taught, actions.by_touch, actions.by_sliders))

    def ratio(self) -> float:
        return self.taught / self.touches if self.touches else 0.0


@dataclass
class LastTouch:
    """What the last applied touch was: the example a teaching would store."""

    pattern: TouchPattern
    before: np.ndarray  # the edited posture before the touch
    context: np.ndarray  # the interpreter's context at the touch
    time_s: float  # the cursor time it was applied at
    delta: np.ndarray  # the change it made


@dataclass
class LoadedUser:
    """A user's interpreter built from the store (``Teaching.load_user``, any thread)."""

    user: str
    method: str
    interpreter: object
    skipped: list[SkippedRow]
    problem: str | None = None
    prior: PriorChoice | None = None  # whose meanings the interpreter starts from (PriorMeanings)


class Teaching:
    """The user's meanings for the editor's robot, and provision mode."""

    def __init__(self, state: EditorState, store: MeaningStore, user: str = DEFAULT_USER,
                 method: str = DEFAULT_METHOD,
                 load: bool = True):
        if method not in METHODS:
            raise ValueError(f"interpreter method {method!r}: expected one of {', '.join(METHODS)}")
        self.state = state
        self.store = store
        self.user = user
        self.method = method
        self.active = False
        self.loading = False  # the user's meanings are being loaded (elsewhere): no teaching until then
        self.loaded = False  # the current user's meanings are in the interpreter
        self.prior: PriorChoice | None = None  # whose meanings the current user starts from
        self.counts = TeachingCounts()
        self.last: LastTouch | None = None
        self.via = "pedal"  # how the last meaning was taught: "pedal" (provision), "pick" or "remember"
        self.actions = ActionCounts()
        self.offer: list[np.ndarray] | None = None  # the alternatives of the last touch, once asked for
        self.offer_index = -1  # which is on show (-1: none, the posture before the touch)
        self._on_show: np.ndarray | None = None  # the posture on show at provision's start or the last alternative
        self._first_free = False  # the first alternative after entering costs no tap: the pedal showed it
        self.alternative_shown = Event()
        self.mode_changed = Event()
        self.user_changed = Event()
        self.counts_changed = Event()
        self.taught = Event()
        self.message = Event()
        self._options = robot_options(state.robot)
        self._built = InterpreterCache()  # built interpreters, so a switch back costs a look-up
        self.interpreter = self.make_interpreter(method)
        robot = state.robot
        try:
            store.register_robot(robot.name, robot.joint_names, [s.name for s in robot.sensors])
        except MeaningStoreError as exc:
            self.message.emit(f"Meaning database: {exc}")
        if load:
            self.select_user(user)

    @property
    def available(self) -> bool:
        """Whether taught meanings are saved (False: a session-only store in memory)."""
        return bool(getattr(self.store, "persistent", True))

    @property
    def pending(self) -> list[Example]:
        """Meanings taught but not yet in the database (it refused them), oldest first."""
        return [example for _, example in self.store.pending]

    def make_interpreter(self, method: str | None = None):
        robot = self.state.robot
        return make(method or self.method, robot.n_sensors, robot.n_joints, **self._options)

    def users(self) -> list[str]:
        try:
            return self.store.users() or [self.user]
        except MeaningStoreError as exc:
            self.message.emit(f"Meaning database: {exc}")
            return [self.user]

    # -- users and methods -------------------------------------------------------------------

    def load_user(self, user: str, method: str | None = None,
                  progress: Callable[[int, int], None] | None = None) -> LoadedUser:
        """``user``'s interpreter of ``method`` built from the store, starting from the other users'
        meanings they chose (``choose_prior``): slow for 100k examples, so the window calls it on a
        worker thread; nothing of the editor is touched here."""
        method = method or self.method
        robot = self.state.robot
        try:
            prior = self.store.prior_choice(user, robot.name)
        except MeaningStoreError:  # unreadable: the load below says why
            prior = None
        users = (user, *prior.users) if prior is not None else (user,)
        key = (user, method, robot.name, users[1:])
        with contextlib.suppress(MeaningStoreError):  # unreadable: the load below says why
            built = self._built.get(key, tuple(self.store.examples_version(u, robot.name) for u in users))
            if built is not None:  # the rows it was built from are the stored rows still
                return LoadedUser(user, method, built.interpreter, built.skipped, prior=prior)
        interpreter = self.make_interpreter(method)
        sizes = (robot.n_sensors, interpreter.n_context, robot.n_joints)
        try:
            read = [self.store.arrays(u, robot.name, sizes, progress if u == user else None) for u in users]
        except MeaningStoreError as exc:
            return LoadedUser(user, method, interpreter, [], str(exc))
        arrays = read[0]
        if len(arrays.touch):
            interpreter.teach_many(arrays.touch, arrays.context, arrays.delta)
        if prior is not None:
            examples = [np.concatenate([r.touch for r in read[1:]]), np.concatenate([r.context for r in read[1:]]),
                        np.concatenate([r.delta for r in read[1:]])]
            interpreter = PriorMeanings(interpreter, lambda: self.make_interpreter(method),
                                        (arrays.touch, arrays.context, arrays.delta), examples, prior)
        self._built.put(key, Built(tuple(r.version for r in read), interpreter, arrays.skipped))
        return LoadedUser(user, method, interpreter, arrays.skipped, prior=prior)

    def use_user(self, loaded: LoadedUser) -> None:
        """Make a loaded user current (on the editor's thread)."""
        if self.active:
            self.leave()
        try:
            self.store.ensure_user(loaded.user)
        except (MeaningStoreError, ValueError) as exc:
            self.message.emit(f"User {loaded.user!r}: {exc}")
            return
        self.user, self.method, self.interpreter = loaded.user, loaded.method, loaded.interpreter
        self.prior = loaded.prior
        self.loaded = True
        self.last = None
        if loaded.problem:
            self.message.emit(f"Meaning database: {loaded.problem}")
        if loaded.skipped:
            first = loaded.skipped[0]
            self.message.emit(f"{len(loaded.skipped)} stored meanings of {loaded.user} could not be read and are "
                              f"left out (row {first.id}: {first.reason})")
        self.user_changed.emit(loaded.user)

    def select_user(self, user: str) -> None:
        """Make ``user`` current (created if new) with their examples, loaded now."""
        self.use_user(self.load_user(user))

    def set_method(self, method: str) -> None:
        """Interpret the current user's touches with ``method`` (built from the same examples)."""
        if method not in METHODS:
            raise ValueError(f"interpreter method {method!r}: expected one of {', '.join(METHODS)}")
        if method != self.method:
            self.use_user(self.load_user(self.user, method))

    # -- other users' meanings as a prior --------------------------------------------------

    def prior_candidates(self) -> list[tuple[str, int]]:
        """The other users with meanings for this robot, and how many each has."""
        try:
            counts = self.store.users_with_counts(self.state.robot.name)
        except MeaningStoreError as exc:
            self.message.emit(f"Meaning database: {exc}")
            return []
        return [(user, count) for user, count in counts if user != self.user and count]

    def can_rank_nearest(self) -> bool:
        """Whether the user has taught enough (``NEAREST_MIN_EXAMPLES``) to find the users nearest them."""
        return self.loaded and not self.loading and self.interpreter.n_examples >= NEAREST_MIN_EXAMPLES

    def choose_prior(self, choice: PriorChoice | None) -> bool:
        """Remember that the current user starts from ``choice`` (None: from their own meanings
        only); loading the user again (``select_user``, or the window's loader) builds it.  A
        refusal is told; returns whether it was remembered."""
        try:
            self.store.set_prior_choice(self.user, self.state.robot.name, choice)
        except (MeaningStoreError, ValueError) as exc:
            self.message.emit(f"Not remembered whose meanings {self.user} starts from: {exc}")
            return False
        return True

    def rank_nearest(self, user: str, method: str,
                     progress: Callable[[int, int], None] | None = None) -> NearestRanking:
        """The other users ranked by how well their meanings predict ``user``'s (interpreted by
        ``method``): slow, so the window calls it on a worker thread.  Raises MeaningStoreError."""
        robot = self.state.robot
        probe = self.make_interpreter(method)
        return rank_nearest(self.store, user, robot.name, (robot.n_sensors, probe.n_context, robot.n_joints),
                            lambda: self.make_interpreter(method), progress)

    def prior_note(self) -> str:
        """What the current user starts from, in a sentence; "" when from their own meanings only."""
        if self.prior is None:
            return ""
        used = getattr(self.interpreter, "n_prior_examples", None)
        count = "" if used is None else f" ({meanings(used)})"
        return (f"Starting from {self.prior.describe()}{count} for the touches {self.user} has not taught "
                "(Users → Use no other user's meanings)")

    def note_touch(self, last: LastTouch) -> None:
        """A touch was applied: it is what a teaching would explain."""
        self.last = last
        self.offer, self.offer_index = None, -1
        self.actions.touches += 1
        self.actions.changed(last.time_s, last.before, last.before + last.delta)
        self.counts.touches += 1
        self.counts.record(self.actions)
        self.counts_changed.emit()

    # -- provision mode ----------------------------------------------------------------------

    def forget_touch(self) -> None:
        """Another document is open: the last touch, and its alternatives, were of the one before."""
        self.last = None
        self.offer, self.offer_index = None, -1
        self.state.touch_allowed = True
        self.state.last_touch = None

    def can_teach(self) -> bool:
        return self.last is not None and not self.loading

    def enter(self) -> bool:
        """Pedal down: back to the posture before the last touch.  False if there is nothing to
        teach.  (The Editor runs this inside its edit path, as one undo step.)"""
        if self.active or not self.can_teach():
            return False
        state = self.state
        if abs(state.cursor_s - self.last.time_s) > 1e-9:
            state.set_cursor(self.last.time_s)
        state.discard_touch()
        state.set_posture_at_cursor(self.last.before)  # first: if this fails, touches stay allowed
        state.touch_allowed = False
        self.active = True
        self.offer, self.offer_index = None, -1
        self._on_show = np.array(self.last.before, float)
        self._first_free = True
        self.actions.pedal_presses += 1
        self.mode_changed.emit(True)
        return True

    def next_alternative(self) -> tuple[int, int] | None:
        """In provision: show the next alternative meaning of the touch (after the last one, the
        posture before the touch again); returns (index shown, -1 for that posture; how many there
        are), None when the interpreter offers none.  (The Editor runs this inside its edit path.)"""
        if not self.active or self.last is None:
            return None
        last = self.last
        if self.offer is None:
            offered = getattr(self.interpreter, "alternatives", None)
            self.offer = [] if offered is None else [np.asarray(a, float) for a in
                                                     offered(last.pattern.intensities, last.context, ALTERNATIVES)]
        if not self.offer:
            return None
        self.offer_index = self.offer_index + 1 if self.offer_index + 1 < len(self.offer) else -1
        index = self.offer_index
        posture = last.before if index < 0 else self.state.robot.clamp(last.before + self.offer[index])
        if not self._first_free:
            self.actions.taps += 1
        self._first_free = False
        self.state.set_posture_at_cursor(posture)
        self._on_show = self.state.displayed_posture()
        self.alternative_shown.emit(self.offer_index, len(self.offer))
        self.counts_changed.emit()
        return self.offer_index, len(self.offer)

    @property
    def unchanged(self) -> bool:
        """In provision, and the posture on show is still the one provision or the last
        alternative showed (no slider or hand moved it)."""
        return (self.active and self._on_show is not None
                and bool(np.allclose(self.state.displayed_posture(), self._on_show, atol=1e-9)))

    @property
    def showing_alternative(self) -> bool:
        """An alternative is on show in provision, unchanged by the sliders."""
        return self.offer_index >= 0 and self.unchanged

    def leave(self) -> Example | None:
        """Pedal up: store the example and keep the shown posture; None when nothing changed."""
        if not self.active:
            return None
        self.via = "pick" if self.showing_alternative else "pedal"
        self.active = False
        self.state.touch_allowed = True
        example = self._commit()
        self.mode_changed.emit(False)
        return example

    def remember(self) -> Example | None:
        """RecPoint: the posture on show at the cursor is what the last touch meant."""
        if self.active:
            return self.leave()
        if not self.can_teach():
            return None
        self.via = "remember"
        return self._commit()

    def _commit(self) -> Example | None:
        state, last = self.state, self.last
        if last is None:
            return None
        shown = state.displayed_posture()
        delta = shown - last.before
        if np.max(np.abs(delta), initial=0.0) < 1e-6:
            return None  # no change shown: a zero example would add nothing to the kernel sum
        if self.via == "pick":
            self.actions.picks += 1
        else:  # shown with the sliders, from what was on show
            self.actions.dragged(self._on_show if self.via == "pedal" and self._on_show is not None
                                 else last.before + last.delta, shown)
        self.actions.changed(last.time_s, last.before, shown)
        example = Example(last.pattern.intensities, last.context, delta, state.robot.name,
                          state.motion.name, last.time_s)
        self._built.forget(self.user)  # taught now: no longer what a build from the store gives
        self.interpreter.teach(example.touch, example.context, example.delta)
        self._store(example)
        self.counts.taught += 1
        self.counts.record(self.actions)
        self.last = None  # taught: a second pedal press needs a new touch
        self.counts_changed.emit()
        self.taught.emit(example)
        return example

    def _store(self, example: Example) -> None:
        """Commit ``example`` (after any meanings still pending); a refusal is told, and the store
        keeps the meaning pending."""
        if self.store.pending:
            with contextlib.suppress(MeaningStoreError):  # still refused: the new one joins them below
                self.store.retry_pending()
        try:
            self.store.add_example(self.user, example)
        except MeaningStoreError as exc:
            self.message.emit(f"Meaning not saved ({exc}); {len(self.store.pending)} pending, "
                              f"{self.store.pending_note()}; retried with the next one (Users → Export meanings "
                              "saves them elsewhere)")

    def flush(self) -> bool:
        """Try the pending meanings again; True when none is left."""
        if not self.store.pending:
            return True
        try:
            self.store.retry_pending()
        except MeaningStoreError as exc:
            self.message.emit(f"{len(self.store.pending)} meanings still not saved: {exc}; {self.store.pending_note()}")
            return False
        return True
