//! What several experiments share: open-loop runs, Table I, closed-loop path runs, draw-wire
//! records, a run's summary and files, the lockstep socket for outside controllers, and the
//! paper's figures.

pub mod episode;
pub mod figures;
pub mod lockstep;
pub mod open_loop;
pub mod outputs;
pub mod path;
pub mod table_i;
pub mod wire;
