# lang tests are added here.
