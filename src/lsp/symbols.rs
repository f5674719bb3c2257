//! The names a campaign declares and where it uses them: steps, positions, programs and
//! measurement files, for go-to-definition, find-references, hover and completion.

use crate::syntax::{Campaign, EventKind, Span, Spanned, StepKind};

/// What a name names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// An analysis step (`linear dc_env_0110 …`).
    Step,
    /// A mounting position (`position 1 …`).
    Position,
    /// A field program (`program LIN11000XYZ.MAG …`).
    Program,
    /// A measurement file, declared by its row in a day's data table.
    File,
}

impl Kind {
    /// The word for it in messages.
    pub fn word(self) -> &'static str {
        match self {
            Kind::Step => "step",
            Kind::Position => "position",
            Kind::Program => "program",
            Kind::File => "file",
        }
    }
}

/// One occurrence of a name: its declaration or a use.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Occurrence {
    /// What it names.
    pub kind: Kind,
    /// The name, as the campaign matches it (a program without its `.MAG`).
    pub name: String,
    /// Where it is written (a file name with its quotes).
    pub span: Span,
    /// Whether this is the declaration.
    pub declaration: bool,
}

/// Every occurrence of every name in one campaign, in source order.
#[derive(Debug, Clone, Default)]
pub struct Index {
    occurrences: Vec<Occurrence>,
}

/// A program is named with or without its `.MAG`.
fn program_key(name: &str) -> String {
    name.strip_suffix(".MAG").unwrap_or(name).to_owned()
}

impl Index {
    /// The index of `campaign`.
    pub fn of(campaign: &Campaign) -> Self {
        let mut index = Index::default();
        let mut add = |kind: Kind, name: &Spanned<String>, declaration: bool| {
            let key = if kind == Kind::Program {
                program_key(&name.value)
            } else {
                name.value.clone()
            };
            index.occurrences.push(Occurrence {
                kind,
                name: key,
                span: name.span,
                declaration,
            });
        };
        for p in &campaign.positions {
            add(Kind::Position, &p.name, true);
        }
        for p in &campaign.programs {
            add(Kind::Program, &p.name, true);
            for visit in &p.visits {
                add(Kind::Position, visit, false);
            }
        }
        if let Some(defaults) = &campaign.linear_defaults {
            if let Some(f) = &defaults.file {
                add(Kind::File, f, false);
            }
            if let Some(p) = &defaults.position {
                add(Kind::Position, p, false);
            }
        }
        for day in &campaign.days {
            for event in &day.events {
                if let EventKind::Position(p) = &event.kind {
                    add(Kind::Position, p, false);
                }
            }
            for row in &day.rows {
                add(Kind::File, &row.file, true);
                add(Kind::Program, &row.program, false);
                if let Some(p) = &row.position {
                    add(Kind::Position, p, false);
                }
            }
        }
        for step in &campaign.steps {
            add(Kind::Step, &step.name, true);
            for f in step.kind.files() {
                add(Kind::File, f, false);
            }
            match &step.kind {
                StepKind::Linear(s) => {
                    if let Some(p) = &s.position {
                        add(Kind::Position, p, false);
                    }
                }
                StepKind::Offset(s) => {
                    for pair in &s.pairs {
                        add(Kind::Position, &pair.normal, false);
                        add(Kind::Position, &pair.turned, false);
                    }
                }
                StepKind::Thermal(s) => {
                    for input in &s.inputs {
                        add(Kind::Step, input, false);
                    }
                }
                StepKind::Frequency(_) => {}
            }
        }
        index.occurrences.sort_by_key(|o| o.span.start);
        index
    }

    /// The occurrence written at byte `offset` (its end included, where a cursor stands after
    /// typing it).
    pub fn at(&self, offset: usize) -> Option<&Occurrence> {
        self.occurrences
            .iter()
            .find(|o| o.span.start <= offset && offset < o.span.end)
            .or_else(|| self.occurrences.iter().find(|o| o.span.end == offset))
    }

    /// The declaration of `name`, a `kind`.
    pub fn declaration(&self, kind: Kind, name: &str) -> Option<&Occurrence> {
        self.occurrences
            .iter()
            .find(|o| o.declaration && o.kind == kind && o.name == name)
    }

    /// Every occurrence of `name`, a `kind`, declaration included.
    pub fn occurrences_of<'a>(
        &'a self,
        kind: Kind,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Occurrence> + 'a {
        self.occurrences
            .iter()
            .filter(move |o| o.kind == kind && o.name == name)
    }

    /// The declared names of `kind`, in source order.
    pub fn declared(&self, kind: Kind) -> impl Iterator<Item = &Occurrence> {
        self.occurrences
            .iter()
            .filter(move |o| o.declaration && o.kind == kind)
    }
}
