//! The editor's image layer (issue 6): `i` shows the scene's attached image
//! under the curve, in half blocks, redrawn on the current state.

use std::path::Path;

use crossterm::event::{Event, KeyCode, KeyEvent, KeyModifiers};
use flexcurve::app::{self, App};
use flexcurve::scene::Scene;
use ratatui::Terminal;
use ratatui::backend::TestBackend;

fn key(c: char) -> Event {
    Event::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))
}

/// Runs the loop on an 80x24 TestBackend and lists the cells drawn as half
/// blocks.
fn half_blocks(app: &mut App, events: Vec<Event>) -> Vec<usize> {
    let mut terminal = Terminal::new(TestBackend::new(80, 24)).unwrap();
    app::run(&mut terminal, app, &mut events.into_iter(), &mut |_, _| {}).unwrap();
    let buf = terminal.backend().buffer();
    (0..buf.content().len()).filter(|&i| matches!(buf.content()[i].symbol(), "▀" | "▄")).collect()
}

fn fig9() -> App {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig9.json");
    App::new(Scene::load(&path).unwrap(), Some(path)).unwrap()
}

#[test]
fn i_shows_and_hides_the_attached_image() {
    let mut a = fig9();
    assert!(half_blocks(&mut a, vec![]).is_empty(), "hidden at first");
    let shown = half_blocks(&mut a, vec![key('i')]);
    // The S-shaped ribbon (64 units wide along 256) covers a good part of
    // the 80 x 21 canvas.
    assert!(shown.len() > 150, "only {} cells show the image", shown.len());
    assert_eq!(a.message().map(|m| m.text.as_str()), Some("image shown under the curve (i hides it)"));
    // Moving the free end redraws the image on the new equilibrium.
    let moved = half_blocks(&mut a, vec![key('J'), key('J'), key('J')]);
    assert!(moved.len() > 150, "only {} cells after a move", moved.len());
    assert_ne!(shown, moved, "the image follows the curve");
    assert!(half_blocks(&mut a, vec![key('i')]).is_empty(), "hidden again");
    assert_eq!(a.message().map(|m| m.text.as_str()), Some("image hidden (i shows it)"));
}

#[test]
fn i_without_an_image_says_how_to_attach_one() {
    let mut a = App::new(app::default_scene(), None).unwrap();
    let mut terminal = Terminal::new(TestBackend::new(80, 24)).unwrap();
    app::run(&mut terminal, &mut a, &mut vec![key('i')].into_iter(), &mut |_, _| {}).unwrap();
    let text: String = terminal.backend().buffer().content().iter().map(|c| c.symbol()).collect();
    assert!(text.contains("no image attached"), "{text}");
}
