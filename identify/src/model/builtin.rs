//! The models `--model NAME` can name.

/// A model shipped with Sinew that the named-column workflow can fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuiltinModel {
    /// [`ServoPendulum`](crate::servo::ServoPendulum).
    ServoPendulum,
}

/// `--model NAME` names no built-in model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown model `{name}` (known: {known})")]
pub struct UnknownModelError {
    /// The name given.
    pub name: String,
    /// The known names, comma-separated.
    pub known: String,
}

impl BuiltinModel {
    /// Every built-in model.
    pub const ALL: [BuiltinModel; 1] = [BuiltinModel::ServoPendulum];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            BuiltinModel::ServoPendulum => crate::servo::SERVO_PENDULUM,
        }
    }

    /// The model of a name.
    ///
    /// ```
    /// use sinew_identify::model::BuiltinModel;
    /// assert_eq!(BuiltinModel::from_name("servo-pendulum").unwrap(), BuiltinModel::ServoPendulum);
    /// assert!(BuiltinModel::from_name("servo").unwrap_err().to_string().contains("`servo`"));
    /// ```
    pub fn from_name(name: &str) -> Result<Self, UnknownModelError> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| UnknownModelError {
                name: name.to_string(),
                known: Self::ALL.map(BuiltinModel::name).join(", "),
            })
    }
}
