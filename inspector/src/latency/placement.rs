//! Where each process of a latency run runs: CPU affinity is inherited across `fork`/`exec`,
//! so the inspector pins its own thread to a core just before spawning each child.

use pipeline::{WaitArgs, WaitKind};

/// Which core each process runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Placement {
    /// Core of `sim-publisher`.
    pub publisher: usize,
    /// Core of `classifier run`.
    pub classifier: usize,
    /// Core of the inspector.
    pub inspector: usize,
}

impl Placement {
    /// The default of each strategy (reasons in docs/pipeline.md, "Placement").
    pub fn default_for(kind: WaitKind) -> Self {
        match kind {
            // Every hop a same-core hand-over: the receiver runs as soon as the sender sleeps,
            // on a core that is awake, instead of waking the other, halted vCPU.
            WaitKind::Event => Self {
                publisher: 1,
                classifier: 1,
                inspector: 1,
            },
            // Two pollers need two cores: the classifier polls alone on core 1, the inspector
            // on core 0, which it yields to the publisher's short sends.
            WaitKind::Spin | WaitKind::Hybrid => Self {
                publisher: 0,
                classifier: 1,
                inspector: 0,
            },
        }
    }

    /// Whether another pipeline process runs on `core` too (a poller there must yield).
    pub(super) fn shared(&self, core: usize, pinned: bool) -> bool {
        let on_core = [self.publisher, self.classifier, self.inspector]
            .iter()
            .filter(|&&c| c == core)
            .count();
        !pinned || on_core > 1
    }

    /// `wait` for the process on `core`: polls yield there when another process shares it.
    pub(super) fn wait_on(&self, core: usize, pinned: bool, wait: WaitArgs) -> WaitArgs {
        WaitArgs {
            yield_polls: wait.yield_polls || self.shared(core, pinned),
            ..wait
        }
    }

    pub(super) fn parse(text: &str) -> Result<Self, String> {
        let cores: Vec<usize> = text
            .split(',')
            .map(|c| c.trim().parse::<usize>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("--cores wants three core numbers like 0,1,0, got {text:?}"))?;
        match cores[..] {
            [publisher, classifier, inspector] => Ok(Self {
                publisher,
                classifier,
                inspector,
            }),
            _ => Err(format!(
                "--cores wants three core numbers (sim-publisher,classifier,inspector), got {text:?}"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spin() -> WaitArgs {
        WaitArgs {
            kind: WaitKind::Spin,
            ..WaitArgs::default()
        }
    }

    #[test]
    fn a_poller_yields_exactly_where_it_shares_its_core() {
        let split = Placement::default_for(WaitKind::Spin);
        // The classifier polls alone on its core, the inspector shares one with the publisher.
        assert!(!split.wait_on(split.classifier, true, spin()).yield_polls);
        assert!(split.wait_on(split.inspector, true, spin()).yield_polls);
        // Unpinned, every process may share a core with any other.
        assert!(split.wait_on(split.classifier, false, spin()).yield_polls);
        // Asked for on the command line: everywhere.
        let asked = WaitArgs {
            yield_polls: true,
            ..spin()
        };
        assert!(split.wait_on(split.classifier, true, asked).yield_polls);
        let apart = Placement::parse("0,1,1").unwrap();
        assert!(!apart.wait_on(apart.publisher, true, spin()).yield_polls);
        assert!(apart.wait_on(apart.inspector, true, spin()).yield_polls);
    }

    #[test]
    fn cores_are_three_numbers() {
        assert_eq!(
            Placement::parse("0, 1,0"),
            Ok(Placement {
                publisher: 0,
                classifier: 1,
                inspector: 0
            })
        );
        assert!(Placement::parse("0,1").is_err());
        assert!(Placement::parse("a,b,c").is_err());
    }
}
