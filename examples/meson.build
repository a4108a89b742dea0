# Example programs that use only the public API are added here as they come.
