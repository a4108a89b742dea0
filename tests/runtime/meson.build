# runtime tests are added here.
