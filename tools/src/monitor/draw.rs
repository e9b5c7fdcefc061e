//! One screen of the monitor (ratatui): the arm tabs, the arm's state, joints and tip against
//! the reference, the latency table, the last events, the tip path against the reference
//! path, the status line and the keys.

use super::app::App;
use super::arm_view::{ArmView, PATH_S};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph, Row, Table, Tabs};
use ratatui::Frame;

/// Draws the whole screen.
pub fn draw(frame: &mut Frame, app: &mut App) {
    let [tabs, top, middle, status, keys] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Length(9),
        Constraint::Min(8),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(frame.area());
    let titles: Vec<Line> = app
        .arms
        .iter()
        .map(|a| {
            let name = if a.live {
                a.label.clone()
            } else {
                format!("{} (not live)", a.label)
            };
            Line::from(name)
        })
        .collect();
    frame.render_widget(
        Tabs::new(titles)
            .select(app.selected)
            .highlight_style(Style::default().add_modifier(Modifier::REVERSED))
            .block(Block::default().title("armloop monitor ")),
        tabs,
    );
    let line = app.line.clone();
    frame.render_widget(
        Paragraph::new(line).style(Style::default().fg(Color::Yellow)),
        status,
    );
    frame.render_widget(
        Paragraph::new(app.keys_line()).style(Style::default().add_modifier(Modifier::DIM)),
        keys,
    );
    let Some(arm) = app.arms.get_mut(app.selected) else {
        frame.render_widget(
            Paragraph::new("no arm is live (waiting; `armloop up` starts one)"),
            top,
        );
        return;
    };
    let view = &mut arm.view;
    let [state_area, joints_area] =
        Layout::horizontal([Constraint::Percentage(40), Constraint::Percentage(60)]).areas(top);
    frame.render_widget(state_panel(view), state_area);
    frame.render_widget(joints_panel(view), joints_area);
    let [left, plot] =
        Layout::horizontal([Constraint::Percentage(55), Constraint::Percentage(45)]).areas(middle);
    let [latency, events] =
        Layout::vertical([Constraint::Length(8), Constraint::Min(3)]).areas(left);
    draw_latency(frame, view, latency);
    frame.render_widget(events_panel(view, events), events);
    draw_path(frame, view, plot);
}

fn state_panel(v: &ArmView) -> Paragraph<'static> {
    let mut lines = Vec::new();
    match &v.status {
        Some(s) => {
            let style = match s.state.as_str() {
                "faulted" | "stopping" => Style::default().fg(Color::Red),
                "running" | "approaching" => Style::default().fg(Color::Green),
                _ => Style::default(),
            };
            lines.push(Line::from(vec![
                Span::raw("state      "),
                Span::styled(s.state.clone(), style.add_modifier(Modifier::BOLD)),
            ]));
            lines.push(Line::from(format!(
                "fault      {}",
                if s.fault.is_empty() { "none" } else { &s.fault }
            )));
            lines.push(Line::from(format!("law        {}", s.law)));
            lines.push(Line::from(format!(
                "uptime     {:.1} s   period {:.0} µs",
                s.uptime_s, s.period_us
            )));
            lines.push(Line::from(format!("cycles     {}", s.cycles)));
            lines.push(Line::from(format!(
                "misses     {}   frames lost {}",
                s.deadline_misses, s.frames_lost
            )));
            lines.push(Line::from(format!(
                "plant      {}",
                if s.plant_alive { "alive" } else { "DEAD" }
            )));
        }
        None => lines.push(Line::from(
            "no status frame (not a service-mode controller?)",
        )),
    }
    Paragraph::new(lines).block(Block::bordered().title(format!(" {} ", v.arm)))
}

fn joints_panel(v: &ArmView) -> Paragraph<'static> {
    let mut lines = Vec::new();
    match v.latest {
        Some(f) => {
            lines.push(Line::from(format!(
                "q     [rad] {:>10.4} {:>10.4}   cycle {}",
                f.q[0], f.q[1], f.cycle
            )));
            lines.push(Line::from(format!(
                "q_ref [rad] {:>10.4} {:>10.4}",
                f.q_ref[0], f.q_ref[1]
            )));
            lines.push(Line::from(format!(
                "x     [mm]  {:>10.2} {:>10.2}",
                f.x[0] * 1e3,
                f.x[1] * 1e3
            )));
            lines.push(Line::from(format!(
                "x_ref [mm]  {:>10.2} {:>10.2}",
                f.x_ref[0] * 1e3,
                f.x_ref[1] * 1e3
            )));
            lines.push(Line::from(format!(
                "error [mm]  {:>10.3} now {:>9.3} max over {PATH_S:.0} s",
                v.tracking_error_m().unwrap_or(0.0) * 1e3,
                v.tracking_error_max_m().unwrap_or(0.0) * 1e3
            )));
            lines.push(Line::from(format!(
                "t     [s]   {:>10.3}   tau [N m] {:.3} {:.3}",
                f.t_s, f.tau[0], f.tau[1]
            )));
        }
        None => lines.push(Line::from("no telemetry yet")),
    }
    Paragraph::new(lines).block(Block::bordered().title(" joints and tip "))
}

fn draw_latency(frame: &mut Frame, v: &mut ArmView, area: Rect) {
    let block = Block::bordered().title(" latency (from telemetry) ");
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let [table, counts] =
        Layout::vertical([Constraint::Min(1), Constraint::Length(1)]).areas(inner);
    frame.render_widget(latency_table(v), table);
    frame.render_widget(
        Paragraph::new(format!(
            "telemetry seen {}  missed {}  skipped releases {}",
            v.gaps.seen, v.gaps.missed, v.gaps.skipped
        )),
        counts,
    );
}

fn latency_table(v: &mut ArmView) -> Table<'static> {
    let row = |name: &str, p: super::window::Percentiles| {
        Row::new(vec![
            name.to_string(),
            format!("{:.1}", p.p50),
            format!("{:.1}", p.p99),
            format!("{:.1}", p.p999),
            format!("{:.1}", p.max),
            p.count.to_string(),
        ])
    };
    let rows = vec![
        row("wake-up, last 1 s", v.wakeup.last_second()),
        row("wake-up, since start", v.wakeup.since_start()),
        row("execution, last 1 s", v.execution.last_second()),
        row("execution, since start", v.execution.since_start()),
    ];
    Table::new(
        rows,
        [
            Constraint::Length(23),
            Constraint::Length(8),
            Constraint::Length(8),
            Constraint::Length(8),
            Constraint::Length(8),
            Constraint::Min(6),
        ],
    )
    .header(
        Row::new(vec!["latency [µs]", "p50", "p99", "p99.9", "max", "n"])
            .style(Style::default().add_modifier(Modifier::BOLD)),
    )
}

fn events_panel(v: &ArmView, area: Rect) -> Paragraph<'static> {
    let rows = area.height.saturating_sub(2) as usize;
    let lines: Vec<Line> = v
        .events
        .iter()
        .rev()
        .take(rows)
        .rev()
        .map(|e| {
            Line::from(format!(
                "{:>10.3} {:<10} {:<16} {}",
                e.t_s, e.source, e.kind, e.reason
            ))
        })
        .collect();
    Paragraph::new(lines).block(Block::bordered().title(" last events "))
}

fn draw_path(frame: &mut Frame, v: &ArmView, area: Rect) {
    let tip: Vec<(f64, f64)> = v
        .path
        .iter()
        .map(|p| (p.x[0] * 1e3, p.x[1] * 1e3))
        .collect();
    let reference: Vec<(f64, f64)> = v
        .path
        .iter()
        .map(|p| (p.x_ref[0] * 1e3, p.x_ref[1] * 1e3))
        .collect();
    let bounds = |pick: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = tip
            .iter()
            .chain(reference.iter())
            .map(pick)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if lo.is_finite() {
            // At least 2 mm across, so a resting arm's noise does not fill the plot.
            let pad = ((hi - lo) * 0.1).max(1.0);
            [lo - pad, hi + pad]
        } else {
            [0.0, 1.0]
        }
    };
    let bx = bounds(|p| p.0);
    let by = bounds(|p| p.1);
    let label = |b: [f64; 2]| vec![format!("{:.0}", b[0]), format!("{:.0}", b[1])];
    let chart = Chart::new(vec![
        Dataset::default()
            .name("reference")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::DarkGray))
            .data(&reference),
        Dataset::default()
            .name("tip")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::default().fg(Color::Cyan))
            .data(&tip),
    ])
    .block(Block::bordered().title(format!(" tip path, last {PATH_S:.0} s [mm] ")))
    .x_axis(Axis::default().bounds(bx).labels(label(bx)))
    .y_axis(Axis::default().bounds(by).labels(label(by)));
    frame.render_widget(chart, area);
}
