//! Completion: what may be written where the cursor stands, from the text before it (which
//! need not parse while it is being typed) and the names of the campaign as last checked.

use lsp_types::{CompletionItem, CompletionItemKind};

use super::document::Document;
use super::symbols::Kind;
use crate::syntax::lower::keywords;

/// Unit symbols, as the grammar reads them.
const UNITS: &[(&str, &str)] = &[
    ("nT", "magnetic field"),
    ("µT", "magnetic field (1000 nT)"),
    ("pT", "magnetic field (0.001 nT)"),
    ("enT", "engineering nT (counts × conversion)"),
    ("nT/count", "conversion factor"),
    ("°C", "temperature"),
    ("degC", "temperature"),
    ("K", "temperature (0 K = −273.15 °C)"),
    ("e°C", "engineering temperature (uncalibrated thermistor)"),
    ("ms", "duration"),
    ("s", "duration"),
    ("min", "duration"),
    ("h", "duration"),
    ("Hz", "frequency"),
    ("deg", "angle"),
    ("°", "angle"),
    ("arcmin", "angle"),
    ("arcsec", "angle"),
    ("V", "voltage"),
    ("A", "current"),
    ("ppm", "ratio (a relative error)"),
    ("%", "ratio (a relative error)"),
];

/// What the text before the cursor says is wanted.
#[derive(Debug, PartialEq, Eq)]
enum Wanted {
    Names(Kind),
    Units,
    Keywords(Vec<&'static str>),
    /// The words a setting takes after its keyword (`corner crossing|fit`).
    Choices(&'static [&'static str]),
    /// A part or channel the instrument declares, after the keyword that names one.
    Declared(Declared),
    /// Nothing the language can know: a number, a name being declared, free text.
    Nothing,
}

/// What of the instrument a setting names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Declared {
    /// `sensor` of a measurement step.
    Sensor,
    /// `range` of a measurement step.
    Range,
    /// `mode` of a measurement step.
    Mode,
    /// `sensor` of a thermal fit: a sensor channel, or a sensor's own temperature channel.
    SensorChannel,
    /// `coil` of a thermal fit.
    CoilChannel,
    /// `temperature` of a thermal fit or a sensor: a channel the files hold a column of, or
    /// the sensor channel.
    TemperatureChannel,
}

/// The part or channel a setting names, by the block it is in and the keyword before it.
fn declared_after(head: Option<&str>, keyword: Option<&str>) -> Option<Declared> {
    Some(match (head?, keyword?) {
        ("linear" | "offset" | "frequency", "sensor") => Declared::Sensor,
        ("linear" | "offset" | "frequency", "range") => Declared::Range,
        ("linear" | "offset" | "frequency", "mode") => Declared::Mode,
        ("thermal", "sensor") => Declared::SensorChannel,
        ("thermal", "coil") => Declared::CoilChannel,
        ("thermal" | "sensor", "temperature") => Declared::TemperatureChannel,
        _ => return None,
    })
}

/// The names the campaign's instrument declares of `what`, with what each is.
fn declared(doc: &Document, what: Declared) -> Vec<CompletionItem> {
    use crate::syntax::ChannelRole;
    let Some(instrument) = doc.campaign.as_ref().and_then(|c| c.instrument.as_ref()) else {
        return Vec::new();
    };
    let part = CompletionItemKind::ENUM_MEMBER;
    let channel = CompletionItemKind::VARIABLE;
    match what {
        Declared::Sensor => instrument
            .sensors
            .iter()
            .map(|s| item(&s.name.value, part, "sensor"))
            .collect(),
        Declared::Range => instrument
            .ranges
            .iter()
            .map(|r| item(&r.name.value, part, "field range"))
            .collect(),
        Declared::Mode => instrument
            .modes
            .iter()
            .map(|m| {
                let detail = format!("mode, {} Hz", m.sample_rate.value.value);
                item(&m.name.value, part, &detail)
            })
            .collect(),
        Declared::SensorChannel | Declared::CoilChannel | Declared::TemperatureChannel => {
            instrument
                .channels
                .iter()
                .filter(|c| {
                    let role = c.role.value;
                    match what {
                        Declared::SensorChannel => {
                            instrument.reads_sensor_temperature(&c.name.value)
                        }
                        Declared::CoilChannel => role == ChannelRole::Coil,
                        _ => {
                            role == ChannelRole::Sensor
                                || (role != ChannelRole::Coil && c.column.is_some())
                        }
                    }
                })
                .map(|c| {
                    let role = match c.role.value {
                        ChannelRole::Sensor => "sensor",
                        ChannelRole::Coil => "coil",
                        ChannelRole::Housekeeping => "housekeeping",
                    };
                    let detail = match &c.column {
                        Some(column) => format!("{role} channel, column {}", column.value),
                        None => format!("{role} channel"),
                    };
                    item(&c.name.value, channel, &detail)
                })
                .collect()
        }
    }
}

/// The words that follow a keyword (the words before the cursor on its line, the last last),
/// where the language takes one of a few.
fn choices_after(head: Option<&str>, before: &[String]) -> Option<&'static [&'static str]> {
    const COIL_AXES: &[&str] = &["X_c", "Y_c", "Z_c"];
    let words: Vec<&str> = before.iter().map(String::as_str).collect();
    Some(match (head, words.as_slice()) {
        (None, ["thermal"]) => &["linear", "offset", "frequency"],
        (None, ["program", _]) => &["linearity", "offset", "zero_field", "frequency"],
        (None, ["defaults"]) => &["linear"],
        (Some("campaign"), ["source"]) => &["twin", "data"],
        (Some("campaign"), ["wording"]) => &["plain", "magnetsrode"],
        (Some("campaign"), ["tempctrl"]) => &["heating", "cooling"],
        (Some("instrument"), ["channel", _]) => &["sensor", "coil", "housekeeping"],
        (Some("instrument" | "sensor"), ["spice_frame", _]) => &["id"],
        (Some("instrument" | "sensor"), ["spice_frame", _, "id", _]) => &["relative"],
        (Some("instrument" | "sensor"), ["spice_frame", _, "id", _, "relative", _]) => &["center"],
        (Some("program"), ["axes", ..]) | (Some("program"), ["axis"]) => COIL_AXES,
        (Some("program"), ["dwell", _, _]) => &["zero"],
        (Some("program"), ["dwell", _, _, "zero"]) | (Some("program"), ["zero"]) => &["between"],
        (Some("frequency"), ["field"]) => COIL_AXES,
        (Some("frequency"), ["corner"]) => &["crossing", "fit"],
        (Some(_), ["coil_correction" | "attenuator"]) => &["on", "off"],
        (Some(_), ["earthfield", ..]) => &["dynamic", "fixed", "off"],
        (Some(_), ["offset_trend"]) => &["order"],
        (Some("day"), ["target"]) | (Some("day"), ["at", _, "target"]) => &["off"],
        (Some("day"), ["phase"]) | (Some("day"), ["at", _, "phase"]) => &["default"],
        _ => return None,
    })
}

/// The completions at byte `offset` of the document.
pub fn complete(doc: &Document, offset: usize) -> Vec<CompletionItem> {
    let wanted = wanted(&doc.text, offset);
    match wanted {
        Wanted::Names(kind) => names(doc, kind),
        Wanted::Units => UNITS
            .iter()
            .map(|(unit, what)| item(unit, CompletionItemKind::UNIT, what))
            .collect(),
        // A statement starts with a keyword: no name is valid there.
        Wanted::Keywords(words) => words
            .into_iter()
            .map(|w| item(w, CompletionItemKind::KEYWORD, "keyword"))
            .collect(),
        Wanted::Choices(words) => words
            .iter()
            .map(|w| item(w, CompletionItemKind::ENUM_MEMBER, "value"))
            .collect(),
        Wanted::Declared(what) => declared(doc, what),
        Wanted::Nothing => Vec::new(),
    }
}

fn item(label: &str, kind: CompletionItemKind, detail: &str) -> CompletionItem {
    CompletionItem {
        label: label.to_owned(),
        kind: Some(kind),
        detail: Some(detail.to_owned()),
        ..CompletionItem::default()
    }
}

fn names(doc: &Document, kind: Kind) -> Vec<CompletionItem> {
    let completion_kind = match kind {
        Kind::Step => CompletionItemKind::FUNCTION,
        Kind::Position => CompletionItemKind::ENUM_MEMBER,
        Kind::Program => CompletionItemKind::MODULE,
        Kind::File => CompletionItemKind::FILE,
    };
    let mut seen = std::collections::BTreeSet::new();
    doc.index
        .declared(kind)
        .filter(|o| seen.insert(o.name.clone()))
        .map(|o| {
            let label = match kind {
                Kind::File => format!("'{}'", o.name),
                Kind::Program => doc
                    .campaign
                    .as_ref()
                    .and_then(|c| c.program(&o.name))
                    .map_or(o.name.clone(), |p| p.name.value.clone()),
                _ => o.name.clone(),
            };
            item(&label, completion_kind, kind.word())
        })
        .collect()
}

/// The words of the statement line that opens each block around `offset`, outermost first, and
/// the setting whose `[…]` list the cursor is in (`inputs`, `files`), and the words of the
/// cursor's own line before it; quotes and comments are skipped as the grammar skips them, so
/// an unbalanced quote on an earlier line does not confuse it.
pub(super) fn context(
    text: &str,
    offset: usize,
) -> (Vec<Vec<String>>, Option<String>, Vec<String>) {
    let before = text.get(..offset).unwrap_or(text);
    let mut blocks: Vec<Vec<String>> = Vec::new();
    let mut in_list: Option<String> = None;
    let mut line: Vec<String> = Vec::new();
    let mut word = String::new();
    let mut chars = before.chars().peekable();
    let flush = |word: &mut String, line: &mut Vec<String>| {
        if !word.is_empty() {
            line.push(std::mem::take(word));
        }
    };
    while let Some(c) = chars.next() {
        match c {
            '#' => {
                while chars.peek().is_some_and(|&c| c != '\n' && c != '\r') {
                    chars.next();
                }
            }
            '"' | '\'' => {
                flush(&mut word, &mut line);
                let mut quoted = String::from(c);
                while let Some(&q) = chars.peek() {
                    if q == '\n' || q == '\r' {
                        break;
                    }
                    chars.next();
                    quoted.push(q);
                    if q == '\\' && c == '"' {
                        if let Some(e) = chars.next() {
                            quoted.push(e);
                        }
                    } else if q == c {
                        break;
                    }
                }
                line.push(quoted);
            }
            '{' => {
                flush(&mut word, &mut line);
                blocks.push(std::mem::take(&mut line));
            }
            '}' => {
                flush(&mut word, &mut line);
                blocks.pop();
                line.clear();
            }
            '[' => {
                flush(&mut word, &mut line);
                in_list = line
                    .last()
                    .filter(|w| matches!(w.as_str(), "inputs" | "files"))
                    .cloned();
            }
            ']' => {
                flush(&mut word, &mut line);
                in_list = None;
            }
            '\n' | '\r' | ';' => {
                flush(&mut word, &mut line);
                if in_list.is_none() {
                    line.clear();
                }
            }
            c if c.is_whitespace() || c == ',' => flush(&mut word, &mut line),
            c => word.push(c),
        }
    }
    // The word being typed is what completion replaces; the words before it decide.
    (blocks, in_list, line)
}

fn wanted(text: &str, offset: usize) -> Wanted {
    let (blocks, in_list, line) = context(text, offset);
    let typing = text
        .get(..offset)
        .and_then(|t| t.chars().last())
        .is_some_and(|c| !c.is_whitespace() && !matches!(c, ',' | '[' | '{' | ';'));
    let mut before = line;
    if typing {
        before.pop();
    }
    match in_list.as_deref() {
        Some("inputs") => return Wanted::Names(Kind::Step),
        Some(_) => return Wanted::Names(Kind::File),
        None => {}
    }
    let head: Vec<&str> = blocks
        .last()
        .map(|b| b.iter().map(String::as_str).collect())
        .unwrap_or_default();
    let last = before.last().map(String::as_str);
    let is_number = |w: &str| {
        let w = w.trim_start_matches(['+', '-', '±']);
        !w.is_empty() && w.chars().all(|c| c.is_ascii_digit() || c == '.')
    };
    if let Some(what) = declared_after(head.first().copied(), last) {
        return Wanted::Declared(what);
    }
    match last {
        Some("position" | "visit") => return Wanted::Names(Kind::Position),
        Some("file" | "files") => return Wanted::Names(Kind::File),
        Some("inputs") => return Wanted::Names(Kind::Step),
        Some(w) if is_number(w) => return Wanted::Units,
        _ => {}
    }
    let in_data = head.first() == Some(&"data");
    if in_data && before.len() == 1 && before[0].starts_with('\'') {
        return Wanted::Names(Kind::Program);
    }
    if in_data && before.is_empty() {
        return Wanted::Names(Kind::File);
    }
    if let Some(words) = choices_after(head.first().copied(), &before) {
        return Wanted::Choices(words);
    }
    let mut words = keywords::of_block(&head);
    // Right after a keyword comes its value, which no list holds, and a top-level statement
    // holds one keyword; after a value, a block's line may go on with another keyword
    // (`elevation 45 deg  azimuth 126 deg`, `at 07:42 target -10 °C`).
    let after_keyword = last.is_some_and(|w| words.contains(&w));
    if !before.is_empty() && (head.is_empty() || after_keyword) {
        return Wanted::Nothing;
    }
    if head.first() == Some(&"pairs") || head.first() == Some(&"visit") {
        words.clear();
    }
    Wanted::Keywords(words)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unit_offered_is_one_the_language_reads_and_every_unit_is_offered() {
        use crate::syntax::Unit;
        let offered: Vec<Unit> = UNITS
            .iter()
            .map(|(symbol, _)| Unit::from_symbol(symbol).unwrap_or_else(|| panic!("{symbol}")))
            .collect();
        for unit in [
            Unit::NanoTesla,
            Unit::EngNanoTesla,
            Unit::NanoTeslaPerCount,
            Unit::Celsius,
            Unit::EngCelsius,
            Unit::Millisecond,
            Unit::Second,
            Unit::Minute,
            Unit::Hour,
            Unit::Hertz,
            Unit::Degree,
            Unit::Arcminute,
            Unit::Arcsecond,
            Unit::Volt,
            Unit::Ampere,
            Unit::PartsPerMillion,
            Unit::Percent,
        ] {
            assert!(offered.contains(&unit), "{unit:?} is not offered");
        }
    }

    #[test]
    fn what_is_wanted_follows_the_text_before_the_cursor() {
        let at_end = |t: &str| wanted(t, t.len());
        assert_eq!(
            at_end("thermal linear t {\n    inputs [a, "),
            Wanted::Names(Kind::Step)
        );
        assert_eq!(
            at_end("thermal linear t {\n    inputs [\n        a,\n        b"),
            Wanted::Names(Kind::Step)
        );
        assert_eq!(
            at_end("day 2014-01-10 {\n    position "),
            Wanted::Names(Kind::Position)
        );
        assert_eq!(at_end("linear a {\n    file '"), Wanted::Names(Kind::File));
        assert_eq!(at_end("program P offset {\n    dwell 200 "), Wanted::Units);
        assert_eq!(
            at_end("day 2014-01-10 {\n    data {\n        'a.CCR' "),
            Wanted::Names(Kind::Program)
        );
        assert_eq!(
            at_end("instrument {\n    sam"),
            Wanted::Keywords(keywords::INSTRUMENT.to_vec())
        );
        assert_eq!(
            at_end("# a { comment\nli"),
            Wanted::Keywords(keywords::TOP.to_vec())
        );
        assert_eq!(
            at_end("note \"a { b\"\nlinear a {\n    "),
            Wanted::Keywords(keywords::of_block(&["linear", "a"]))
        );
        assert_eq!(
            at_end("frequency f {\n    corner "),
            Wanted::Choices(&["crossing", "fit"])
        );
        assert_eq!(
            at_end("program P.MAG "),
            Wanted::Choices(&["linearity", "offset", "zero_field", "frequency"])
        );
        assert_eq!(
            at_end("thermal "),
            Wanted::Choices(&["linear", "offset", "frequency"])
        );
        assert_eq!(
            at_end("day 2014-01-10 {\n    at 07:42 target "),
            Wanted::Choices(&["off"])
        );
        assert_eq!(
            at_end("day 2014-01-10 {\n    at 07:42 "),
            Wanted::Keywords(keywords::DAY.to_vec())
        );
        // The parts and channels the instrument declares, after the keyword that names one.
        assert_eq!(
            at_end("linear a {\n    file 'x.CCR'; sensor "),
            Wanted::Declared(Declared::Sensor)
        );
        assert_eq!(
            at_end("offset a {\n    range "),
            Wanted::Declared(Declared::Range)
        );
        assert_eq!(
            at_end("frequency a {\n    mode "),
            Wanted::Declared(Declared::Mode)
        );
        assert_eq!(
            at_end("thermal linear t {\n    temperature "),
            Wanted::Declared(Declared::TemperatureChannel)
        );
        assert_eq!(
            at_end("thermal linear t {\n    coil "),
            Wanted::Declared(Declared::CoilChannel)
        );
        // The campaign's `sensor` is free text.
        assert_eq!(at_end("campaign \"x\" {\n    sensor "), Wanted::Nothing);
        // A name being declared, or free text after a keyword: nothing to offer.
        assert_eq!(at_end("linear "), Wanted::Nothing);
        assert_eq!(at_end("campaign \"x\" {\n    author "), Wanted::Nothing);
    }

    #[test]
    fn the_instruments_parts_and_channels_are_offered_where_a_step_names_one() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/campaigns/helix_2026.camp"
        ))
        .unwrap();
        let doc = Document::new(text.clone(), None);
        let offered = |after: &str| -> Vec<(String, String)> {
            let at = text.find(after).unwrap() + after.len();
            complete(&doc, at)
                .into_iter()
                .map(|i| (i.label, i.detail.unwrap_or_default()))
                .collect()
        };
        let labels =
            |after: &str| -> Vec<String> { offered(after).into_iter().map(|(l, _)| l).collect() };
        assert_eq!(
            labels("linear lin_ob_r0_m20 { file '26-06-08\\09-05-00.CCR'; sensor "),
            ["outboard", "inboard"]
        );
        assert_eq!(
            labels("linear lin_ob_r0_m20 { file '26-06-08\\09-05-00.CCR'; sensor outboard; range "),
            ["R0", "R1", "R2", "R3"]
        );
        assert_eq!(
            offered(
                "frequency ac_ob_burst \"Frequency response of the outboard sensor in burst mode\" {\n    file '26-06-09\\09-50-00.CCR'\n    sensor outboard\n    range R2\n    mode "
            ),
            [
                ("normal".to_owned(), "mode, 16 Hz".to_owned()),
                ("burst".to_owned(), "mode, 64 Hz".to_owned())
            ]
        );
        // A fit is against the sensor's channel or one with a column, never the coil's.
        assert_eq!(
            labels("    coil T_COIL\n    temperature "),
            ["T_OB", "T_IB", "T_ELEC"]
        );
        assert_eq!(labels("    order 1\n    sensor "), ["T_OB", "T_IB"]);
    }
}
