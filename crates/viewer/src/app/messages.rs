//! The messages panel below the sky view.

use super::ViewerApp;
use crate::state::MessageKind;
use eframe::egui::{self, Color32, RichText};

impl ViewerApp {
    pub(super) fn messages(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label(RichText::new("Messages").strong());
            if ui.small_button("clear").clicked() {
                self.state.clear_messages();
            }
        });
        egui::ScrollArea::vertical()
            .stick_to_bottom(true)
            .max_height(70.0)
            .show(ui, |ui| {
                if self.state.messages().is_empty() {
                    ui.label(RichText::new("none").weak());
                }
                for m in self.state.messages() {
                    let colour = match m.kind {
                        MessageKind::Info => ui.visuals().text_color(),
                        MessageKind::Error => Color32::from_rgb(255, 110, 100),
                    };
                    let text = if m.count > 1 {
                        format!("{} (×{})", m.text, m.count)
                    } else {
                        m.text.clone()
                    };
                    ui.colored_label(colour, text);
                }
            });
    }
}
