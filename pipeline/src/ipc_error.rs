//! What goes wrong with iceoryx2, in the project's words: one error type for setting up and
//! using a channel, and the one-line rendering of iceoryx2's own errors. Below the service,
//! stop and heal modules, which all report through it.

/// Errors of setting up or using a channel; each wraps iceoryx2's own error text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum IpcError {
    /// The node could not be created.
    Node(String),
    /// A service could not be opened or created (mismatching settings, bad name, ...).
    Service(String),
    /// A port (publisher, subscriber, notifier, listener) could not be created.
    Port(String),
    /// Sending or receiving failed.
    Transfer(String),
    /// The channel (named here) takes one publisher and already has one.
    PublisherBusy(String),
}

impl core::fmt::Display for IpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            IpcError::Node(e) => write!(f, "cannot create iceoryx2 node: {e}"),
            IpcError::Service(e) => write!(f, "cannot open iceoryx2 service: {e}"),
            IpcError::Port(e) => write!(f, "cannot create iceoryx2 port: {e}"),
            IpcError::Transfer(e) => write!(f, "iceoryx2 transfer failed: {e}"),
            IpcError::PublisherBusy(name) => {
                write!(f, "another publisher is already streaming on {name}")
            }
        }
    }
}

impl core::error::Error for IpcError {}

/// An iceoryx2 error in words, for a one-line message: the innermost name of its Debug form
/// (`PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(HangsInCreation)` becomes
/// "hangs in creation"), because iceoryx2's Display prints the Debug form.
pub fn iox_words(error: &impl core::fmt::Debug) -> String {
    let debug = format!("{error:?}");
    let innermost = debug
        .split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .rfind(|part| part.chars().next().is_some_and(|c| c.is_ascii_uppercase()))
        .unwrap_or("unknown error");
    let mut words = String::new();
    for (i, c) in innermost.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                words.push(' ');
            }
            words.push(c.to_ascii_lowercase());
        } else if c == '_' {
            words.push(' ');
        } else {
            words.push(c);
        }
    }
    words
}
