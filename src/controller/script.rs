//! Input scripts (`TICK OPTION` per line) and the drivers that feed a headless engine.

use super::{Engine, TickReport};
use std::path::Path;
use thiserror::Error;

/// Why an input script could not be read.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ScriptError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// A line is not `TICK OPTION`.
    #[error("{path}:{line}: {message} (expected `TICK OPTION`, e.g. `30 fire`)")]
    Syntax {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A line presses an option the game does not have.
    #[error("{path}:{line}: `{option}` is not an option of this game (options: {})", .options.join(", "))]
    UnknownOption {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// The option pressed.
        option: String,
        /// The options the game offers.
        options: Vec<String>,
    },
}

/// Timed presses: at tick `tick` the player chooses `option`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InputScript {
    /// `(tick, option label)` in file order.
    pub presses: Vec<(u64, String)>,
    /// 1-based source line of each press, for errors (empty for scripts built in code).
    lines: Vec<usize>,
}

impl InputScript {
    /// Parses `TICK OPTION` lines; blank lines and `#` comments are ignored. Ticks must not
    /// decrease. `origin` names the source in errors.
    pub fn parse(text: &str, origin: &str) -> Result<InputScript, ScriptError> {
        let mut presses: Vec<(u64, String)> = Vec::new();
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let syntax = |message: String| ScriptError::Syntax {
                path: origin.to_string(),
                line: i + 1,
                message,
            };
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let (tick, option) = line
                .split_once(char::is_whitespace)
                .ok_or_else(|| syntax(format!("`{line}` has no option after the tick")))?;
            let tick: u64 = tick.parse().map_err(|_| {
                syntax(if tick.bytes().all(|b| b.is_ascii_digit()) {
                    format!("tick {tick} is too large (at most {})", u64::MAX)
                } else {
                    format!("`{tick}` is not a tick number (a whole number, 0 or more)")
                })
            })?;
            let option = option.trim();
            if let Some(&(last, _)) = presses.last()
                && tick < last
            {
                return Err(syntax(format!("tick {tick} comes after tick {last}")));
            }
            presses.push((tick, option.to_string()));
            lines.push(i + 1);
        }
        Ok(InputScript { presses, lines })
    }

    /// Reads and parses a script file.
    pub fn read(path: &Path) -> Result<InputScript, ScriptError> {
        let origin = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ScriptError::Io {
            path: origin.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
            ScriptError::Io {
                path: origin.clone(),
                message: format!("line {line} is not UTF-8 text (is this an input script?)"),
            }
        })?;
        InputScript::parse(&text, &origin)
    }

    /// Checks every option is one the game offers; the error names the line of the file (for
    /// a script built in code, the press's 1-based index).
    pub fn check_options(&self, valid: &[&str], origin: &str) -> Result<(), ScriptError> {
        for (i, (_, option)) in self.presses.iter().enumerate() {
            if !valid.contains(&option.as_str()) {
                return Err(ScriptError::UnknownOption {
                    path: origin.to_string(),
                    line: self.lines.get(i).copied().unwrap_or(i + 1),
                    option: option.clone(),
                    options: valid.iter().map(|s| s.to_string()).collect(),
                });
            }
        }
        Ok(())
    }
}

/// How often the autoplay bot acts on a chance to press: `presses` times in `of`.
///
/// The bot has two chances per decision (the two ticks before it); on each it presses its
/// choice with these odds, so at the default [`PressOdds::HESITANT`] (1 in 2) about a quarter
/// of its choices are never made and the decision takes its default option, as a hesitating
/// player's would. [`PressOdds::ALWAYS`] makes every choice, at the first chance.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct PressOdds {
    /// Chances taken…
    pub presses: u64,
    /// …out of this many.
    pub of: u64,
}

impl PressOdds {
    /// 1 in 2 (the default): about a quarter of the bot's choices go unmade.
    pub const HESITANT: PressOdds = PressOdds { presses: 1, of: 2 };
    /// Every chance: the bot makes every choice.
    pub const ALWAYS: PressOdds = PressOdds { presses: 1, of: 1 };

    /// Whether a roll takes the chance.
    fn take(self, roll: u64) -> bool {
        roll % self.of.max(1) < self.presses
    }
}

impl Default for PressOdds {
    fn default() -> PressOdds {
        PressOdds::HESITANT
    }
}

impl std::str::FromStr for PressOdds {
    type Err = String;

    /// `N/M` (N chances in M, 0 ≤ N ≤ M, M ≥ 1), e.g. `1/2` or `1/1`.
    fn from_str(text: &str) -> Result<PressOdds, String> {
        let bad =
            || format!("`{text}` is not odds N/M with 0 <= N <= M and M >= 1, e.g. 1/2 or 1/1");
        let (n, m) = text.split_once('/').ok_or_else(bad)?;
        let (presses, of): (u64, u64) = (
            n.trim().parse().map_err(|_| bad())?,
            m.trim().parse().map_err(|_| bad())?,
        );
        if of == 0 || presses > of {
            return Err(bad());
        }
        Ok(PressOdds { presses, of })
    }
}

/// Who plays a headless game.
#[derive(Clone, Debug)]
pub enum Driver {
    /// Nobody: every decision takes its default.
    Idle,
    /// A script of timed presses.
    Script(InputScript),
    /// The game's autoplay bot, seeded: it decides each decision late, within the tick or two
    /// before it, as a person reacting to the screen would, and hesitates
    /// ([`PressOdds::HESITANT`]: about a quarter of its choices go unmade).
    Autoplay(u64),
    /// The autoplay bot with the odds of acting on each chance set.
    AutoplayWith {
        /// The seed, then the bot's random state.
        state: u64,
        /// How often it acts on a chance to press.
        odds: PressOdds,
    },
}

impl Driver {
    /// Presses whatever is due before tick `tick` is executed.
    pub fn before_tick(&mut self, engine: &mut Engine, tick: u64) {
        match self {
            Driver::Idle => {}
            Driver::Script(script) => {
                for (t, option) in &script.presses {
                    if *t == tick {
                        engine.press(option);
                    }
                }
            }
            Driver::Autoplay(state) => autoplay(engine, tick, state, PressOdds::HESITANT),
            Driver::AutoplayWith { state, odds } => autoplay(engine, tick, state, *odds),
        }
    }
}

/// The bot decides late, as a player reacting to the screen does: only once the open decision
/// is at most a tick away, so every option stays in the frame tree until then (the planner's
/// demanding case); on each such tick it acts with `odds`.
fn autoplay(engine: &mut Engine, tick: u64, state: &mut u64, odds: PressOdds) {
    let due = engine.open_decision_tick().is_some_and(|t| t <= tick + 1);
    let roll = splitmix(state);
    if due
        && odds.take(roll)
        && let Some(option) = engine.autoplay_choice(splitmix(state))
    {
        engine.press(option);
    }
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Plays `ticks` ticks headless, calling `each` after every tick.
pub fn run_headless(
    engine: &mut Engine,
    driver: &mut Driver,
    ticks: u64,
    mut each: impl FnMut(&Engine, &TickReport),
) {
    for _ in 0..ticks {
        if engine.is_over() {
            break;
        }
        let tick = engine.current_tick();
        driver.before_tick(engine, tick);
        let report = engine.tick();
        each(engine, &report);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn press_odds_parse_and_the_default_is_one_in_two() {
        assert_eq!("1/2".parse::<PressOdds>(), Ok(PressOdds::HESITANT));
        assert_eq!(
            " 3 / 4 ".parse::<PressOdds>(),
            Ok(PressOdds { presses: 3, of: 4 })
        );
        for bad in ["2/1", "1/0", "half", "1/x"] {
            let e = bad.parse::<PressOdds>().unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
        let taken = (0..1000u64)
            .filter(|&r| PressOdds::HESITANT.take(r))
            .count();
        assert_eq!(taken, 500);
        assert!((0..100u64).all(|r| PressOdds::ALWAYS.take(r)));
    }

    #[test]
    fn parses_lines_and_comments() {
        let s = InputScript::parse("# demo\n10 fire\n\n12  left  # turn\n", "x").unwrap();
        assert_eq!(s.presses, vec![(10, "fire".into()), (12, "left".into())]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = InputScript::parse("1 fire\nabc fire\n", "in.txt").unwrap_err();
        assert!(e.to_string().starts_with("in.txt:2:"), "{e}");
        let e = InputScript::parse("5 fire\n3 fire\n", "in.txt").unwrap_err();
        assert!(e.to_string().contains("in.txt:2"));
        let e = InputScript::parse("7\n", "in.txt").unwrap_err();
        assert!(e.to_string().contains("no option"));
    }

    #[test]
    fn unknown_options_name_their_file_line() {
        let s = InputScript::parse("# demo\n10 fire\n\n12 jump\n", "in.txt").unwrap();
        let e = s.check_options(&["fire", "wait"], "in.txt").unwrap_err();
        assert_eq!(
            e.to_string(),
            "in.txt:4: `jump` is not an option of this game (options: fire, wait)"
        );
    }
}
