//! Every change the editor can make is an [`Action`] value: the keymap
//! produces them, [`super::update::update`] applies them. Actions are plain
//! data (serializable), so a key script, a recording or a test can name them.
//!
//! A count (`10l`) is never inside an action: it is passed beside it.

use serde::{Deserialize, Serialize};

/// One editing command. Mouse actions carry terminal cells (column, row),
/// which the update maps to the world through the last drawn canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    // Moves of the selected vertex: a prescribed position.
    MoveLeft,
    MoveDown,
    MoveUp,
    MoveRight,
    MoveLeftLarge,
    MoveDownLarge,
    MoveUpLarge,
    MoveRightLarge,
    // Selection.
    NextVertex,
    PrevVertex,
    FirstVertex,
    /// The last vertex; with a count N, vertex N.
    LastVertex,
    GotoVertex(usize),
    // History.
    Undo,
    Redo,
    // Pins (toggles) of the selected vertex.
    PinPosition,
    PinRotation,
    PinX,
    PinY,
    Clamp,
    Unpin,
    // Prescribed rotation and applied moment.
    RotateCcw,
    RotateCw,
    MomentCcw,
    MomentCw,
    ClearMoment,
    // Model and display.
    CycleModel,
    ToggleTheory,
    ToggleGhost,
    ToggleImage,
    ZoomIn,
    ZoomOut,
    PanLeft,
    PanDown,
    PanUp,
    PanRight,
    Fit,
    // Modes.
    Help,
    HelpScrollDown,
    HelpScrollUp,
    CommandLine,
    /// An edit of the command line being typed (a backspace on an empty
    /// one leaves it).
    CommandEdit(super::line_edit::Edit),
    CommandExecute,
    Cancel,
    /// The message cleared, nothing else (the Esc of an Esc and a digit
    /// read as one Alt+digit: the digit starts a count). Bound to no key.
    ClearMessage,
    /// The whole screen painted again (after stray output scrolled it).
    Redraw,
    ConfirmYes,
    ConfirmNo,
    Save,
    Quit,
    ForceQuit,
    // Mouse, in terminal cells.
    MousePress { col: u16, row: u16 },
    MouseDrag { col: u16, row: u16 },
    MouseRelease,
    ZoomInAt { col: u16, row: u16 },
    ZoomOutAt { col: u16, row: u16 },
}

impl Action {
    /// Whether the action changes the mechanics, and so runs a solve.
    pub fn solves(self) -> bool {
        use Action::*;
        matches!(
            self,
            MoveLeft
                | MoveDown
                | MoveUp
                | MoveRight
                | MoveLeftLarge
                | MoveDownLarge
                | MoveUpLarge
                | MoveRightLarge
                | PinPosition
                | PinRotation
                | PinX
                | PinY
                | Clamp
                | Unpin
                | RotateCcw
                | RotateCw
                | MomentCcw
                | MomentCw
                | ClearMoment
                | CycleModel
                | ToggleTheory
                | MouseDrag { .. }
        )
    }
}
