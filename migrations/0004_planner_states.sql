-- 0004_planner_states: each input's planner state, as its own record.
--
-- JournalEntry::planner: where the robot's loop-closing planner stood after
-- the input (core/planning/planner_state.h), so a restart or a restoration
-- resumes it exactly instead of re-deriving it from the ack's navigation
-- (which does not carry since_target_chosen_m or max_attempts). One row per
-- journal row with the same (map_id, robot_id, seq); a replay replaces it with
-- the ack. mode is PlannerMode's value (1 exploration, 2 loop closing, 3 active
-- validation); the pending_* columns are NULL unless a closure is being
-- validated (pending_visit also while the robot has not been sent yet).
--
-- Applied by storage/sqlite/schema_migrator.cc inside one transaction, which
-- also sets PRAGMA user_version = 4. Journal rows written before have no
-- planner row: the server reads their planner from the ack as before.

CREATE TABLE planner_states (
  map_id                   INTEGER NOT NULL REFERENCES maps (map_id),
  robot_id                 TEXT NOT NULL,
  seq                      INTEGER NOT NULL,
  mode                     INTEGER NOT NULL CHECK (mode IN (1, 2, 3)),
  distance_since_closure_m REAL NOT NULL,
  target_node              INTEGER,
  since_target_chosen_m    REAL NOT NULL,
  pending_closure          INTEGER,
  pending_matched          INTEGER,
  pending_restore_to       INTEGER,
  pending_attempt          INTEGER,
  pending_max_attempts     INTEGER,
  pending_visit            INTEGER,
  pending_undo_x           REAL,
  pending_undo_y           REAL,
  pending_undo_theta       REAL,
  PRIMARY KEY (map_id, robot_id, seq),
  CHECK ((pending_closure IS NULL) = (pending_matched IS NULL))
) WITHOUT ROWID;
