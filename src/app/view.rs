//! The view: `Widget for &App`. It borrows the app and changes nothing but
//! the remembered canvas area (a `Cell`, for mouse mapping).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::widgets::Widget;

use super::App;

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let _ = (area, buf);
    }
}
