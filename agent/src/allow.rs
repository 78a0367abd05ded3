//! The external programs an agent runs: whole command lines, each its program resolved on
//! the agent's `PATH` and its arguments exactly as given.
//!
//! Why the whole line and not the program alone: the programs of external components are
//! mostly interpreters (`python3 controller.py`), and allowing `python3` would allow any
//! script, that is any code. Why the program resolved: `python3` in a scenario means
//! whatever the agent finds first on its `PATH`, so `python3` and `/venv/bin/python3` are
//! the same allowed program when that is where it is found. The path is not resolved
//! through symbolic links: a virtual environment's `python3` is a link, and run by its
//! own path it finds its environment's packages (run by the link's target it would not).

use std::path::{Path, PathBuf};

/// One command line an agent may run (with `--describe` or `--launch FILE` after it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AllowedCommand {
    /// The program, an absolute path.
    pub program: PathBuf,
    pub arguments: Vec<String>,
}

/// Why a command line cannot be allowed or run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    #[error("names no program")]
    Empty,
    #[error("a quote is not closed")]
    Unclosed,
    #[error("program '{0}' is not found on the agent's PATH")]
    NotFound(String),
    #[error("program '{0}' is a relative path: give it absolute, or a name found on PATH")]
    Relative(String),
}

impl AllowedCommand {
    /// `--allow-command` as a shell would split it: words apart by spaces, a word in
    /// single quotes taken as is, a backslash escaping the next character (what the
    /// agent's refusal shows can be pasted back).
    pub fn parse(text: &str) -> Result<AllowedCommand, CommandError> {
        let words = split_words(text)?;
        AllowedCommand::of(&words)
    }

    /// The command line `words` names, its program resolved.
    pub fn of(words: &[String]) -> Result<AllowedCommand, CommandError> {
        let (program, arguments) = words.split_first().ok_or(CommandError::Empty)?;
        Ok(AllowedCommand {
            program: resolve_program(program)?,
            arguments: arguments.to_vec(),
        })
    }

    /// The program and its arguments, as run.
    pub fn argv(&self) -> Vec<String> {
        std::iter::once(self.program.to_string_lossy().into_owned())
            .chain(self.arguments.iter().cloned())
            .collect()
    }

    /// As a person would type it.
    pub fn shown(&self) -> String {
        kind_external::shown_command(&self.argv())
    }
}

/// Where `program` is: an absolute path as it is, a bare name the first executable file
/// of that name in the agent's `PATH`.
fn resolve_program(program: &str) -> Result<PathBuf, CommandError> {
    if program.is_empty() {
        return Err(CommandError::Empty);
    }
    if program.contains('/') {
        let path = Path::new(program);
        return if path.is_absolute() {
            Ok(path.to_path_buf())
        } else {
            Err(CommandError::Relative(program.to_string()))
        };
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .filter(|dir| dir.is_absolute())
        .map(|dir| dir.join(program))
        .find(|candidate| is_executable(candidate))
        .ok_or_else(|| CommandError::NotFound(program.to_string()))
}

fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

fn split_words(text: &str) -> Result<Vec<String>, CommandError> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        match c {
            c if c.is_whitespace() => words.extend(word.take()),
            '\'' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('\'') => break,
                        Some(c) => w.push(c),
                        None => return Err(CommandError::Unclosed),
                    }
                }
            }
            '\\' => {
                let escaped = chars.next().ok_or(CommandError::Unclosed)?;
                word.get_or_insert_with(String::new).push(escaped);
            }
            c => word.get_or_insert_with(String::new).push(c),
        }
    }
    words.extend(word);
    if words.is_empty() {
        return Err(CommandError::Empty);
    }
    Ok(words)
}

/// The allowed command `requested` is, resolved as run; `None` if it is none of them
/// (or its program is not found here).
pub fn find<'a>(allowed: &'a [AllowedCommand], requested: &[String]) -> Option<&'a AllowedCommand> {
    let requested = AllowedCommand::of(requested).ok()?;
    allowed.iter().find(|a| **a == requested)
}

/// The allowed commands for a refusal: `none` when there are none.
pub fn listed(allowed: &[AllowedCommand]) -> String {
    if allowed.is_empty() {
        "none".into()
    } else {
        allowed
            .iter()
            .map(|a| format!("`{}`", a.shown()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_command_line_splits_as_a_shell_would_and_back() {
        assert_eq!(
            split_words("  sh  /opt/a\\ b.py 'c d' 'it'\\''s' ''").unwrap(),
            words(&["sh", "/opt/a b.py", "c d", "it's", ""])
        );
        assert_eq!(split_words("sh 'x"), Err(CommandError::Unclosed));
        assert_eq!(split_words("   "), Err(CommandError::Empty));
        let command = AllowedCommand::parse("/bin/sh '/opt/my ctl.py' --gain=2").unwrap();
        assert_eq!(AllowedCommand::parse(&command.shown()).unwrap(), command);
    }

    #[test]
    fn the_program_is_resolved_on_path_and_the_arguments_match_exactly() {
        // `sh` is on every PATH this runs with; which one is the PATH's business.
        let sh = AllowedCommand::parse("sh /opt/x.py").unwrap();
        assert!(sh.program.is_absolute() && sh.program.ends_with("sh"));
        let allowed = [sh.clone()];
        let absolute = sh.program.to_string_lossy().into_owned();
        assert_eq!(find(&allowed, &words(&["sh", "/opt/x.py"])), Some(&sh));
        assert_eq!(find(&allowed, &words(&[&absolute, "/opt/x.py"])), Some(&sh));
        assert_eq!(find(&allowed, &words(&["sh", "/opt/y.py"])), None);
        assert_eq!(find(&allowed, &words(&["sh", "/opt/x.py", "-c"])), None);
        assert_eq!(find(&allowed, &words(&["sh"])), None);
        assert_eq!(find(&allowed, &words(&["./sh", "/opt/x.py"])), None);
        assert_eq!(
            AllowedCommand::parse("no-such-program-here x"),
            Err(CommandError::NotFound("no-such-program-here".into()))
        );
        assert_eq!(
            AllowedCommand::parse("bin/sh"),
            Err(CommandError::Relative("bin/sh".into()))
        );
        assert_eq!(listed(&[]), "none");
        assert_eq!(listed(&allowed), format!("`{absolute} /opt/x.py`"));
    }
}
